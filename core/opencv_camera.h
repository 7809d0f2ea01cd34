// A camera's K and distortion as the cv::Mat that OpenCV's functions and files take. Header-only
// and included only by source files that use OpenCV themselves (core's opencv.yml writer, eval's
// rectification): no public header of core includes it, so stereocal_core's users need no OpenCV.
#pragma once

// Eigen must come before opencv2/core/eigen.hpp.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>

#include "core/camera_model.h"

namespace stereocal {

inline cv::Mat OpenCvCameraMatrix(const CameraModel& c) {
  cv::Mat k;
  cv::eigen2cv(c.K(), k);
  return k;
}

// A 1 x N row (CameraModel::OpenCvDistortion); `what` names the file or step in its error.
inline cv::Mat OpenCvDistortionRow(const CameraModel& c, const std::string& what) {
  return cv::Mat(c.OpenCvDistortion(what), true).reshape(1, 1);
}

}  // namespace stereocal
