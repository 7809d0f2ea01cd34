// Eigen (through our headers) must come before opencv2/core/eigen.hpp.
#include "core/rectify.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"

namespace stereocal {

Rectification StereoRectify(const StereoRig& rig, double alpha) {
  if (!rig.left.SameSize(rig.right)) {
    throw InputError("rectification: left and right image sizes differ (" +
                     std::to_string(rig.left.width) + "x" + std::to_string(rig.left.height) +
                     " and " + std::to_string(rig.right.width) + "x" +
                     std::to_string(rig.right.height) + ")");
  }
  cv::Mat K1, K2, R, T, R1, R2, P1, P2, Q;
  cv::eigen2cv(rig.left.K(), K1);
  cv::eigen2cv(rig.right.K(), K2);
  cv::eigen2cv(rig.right_from_left.RotationMatrix(), R);
  cv::eigen2cv(rig.right_from_left.translation, T);
  // PINHOLE has no distortion vector; OpenCV takes an empty Mat as "no distortion".
  const cv::Mat d1(rig.left.Distortion(), true), d2(rig.right.Distortion(), true);
  const cv::Size size(rig.left.width, rig.left.height);
  try {
    cv::stereoRectify(K1, d1.empty() ? cv::Mat() : d1, K2, d2.empty() ? cv::Mat() : d2, size, R, T,
                      R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, alpha, size);
  } catch (const cv::Exception& e) {
    throw RuntimeFailure(std::string("cv::stereoRectify failed: ") + e.what());
  }
  Rectification r;
  r.width = size.width;
  r.height = size.height;
  cv::cv2eigen(R1, r.R1);
  cv::cv2eigen(R2, r.R2);
  cv::cv2eigen(P1, r.P1);
  cv::cv2eigen(P2, r.P2);
  cv::cv2eigen(Q, r.Q);
  r.f_px = r.P1(0, 0);
  r.cx1 = r.P1(0, 2);
  r.cx2 = r.P2(0, 2);
  r.cy = r.P1(1, 2);
  r.baseline_m = rig.Baseline();
  return r;
}

}  // namespace stereocal
