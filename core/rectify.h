// The one stereo rectification of the suite: cv::stereoRectify (CALIB_ZERO_DISPARITY) on a rig,
// used by the calibration-file writers (opencv.yml, ROS camera_info) and by `stereocal eval`.
// Eigen types only, so core's public headers stay free of OpenCV (eval adds the remap tables).
#pragma once

#include <Eigen/Core>

#include "core/camera_model.h"

namespace stereocal {

struct Rectification {
  int width = 0, height = 0;           // image size (rectified and original)
  Eigen::Matrix3d R1, R2;              // rect_left_from_left, rect_right_from_right
  Eigen::Matrix<double, 3, 4> P1, P2;  // rectified projections, OpenCV's meaning
  Eigen::Matrix4d Q;                   // disparity-to-depth mapping
  double f_px = 0;                     // rectified focal length
  double baseline_m = 0;               // |T|
  double cx1 = 0, cx2 = 0, cy = 0;     // rectified principal points (cx2 may differ with alpha)
  // Rectified left pixel and disparity -> depth along the rectified z axis.
  double DepthFromDisparity(double d) const { return f_px * baseline_m / (d - (cx1 - cx2)); }
};

// alpha as cv::stereoRectify (0: only valid pixels, 1: all source pixels); the rectified size is
// the image size. InputError when the cameras' image sizes differ; RuntimeFailure when OpenCV
// fails.
Rectification StereoRectify(const StereoRig& rig, double alpha = 0.0);

}  // namespace stereocal
