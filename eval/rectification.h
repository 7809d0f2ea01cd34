// Rectification with a calibration (OpenCV stereoRectify + initUndistortRectifyMap: pinhole
// rectification with a common virtual camera) and its quality: vertical disparity of SIFT matches
// refined to sub-pixel precision in the rectified pair (docs/evaluation-notes.md).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rectify.h"

namespace stereocal::eval {

// A rig's rectification (core/rectify.h, the one cv::stereoRectify wrapper) with the remap tables
// of both images.
struct RectificationMaps {
  Rectification rect;
  cv::Size size;
  cv::Mat map1x, map1y, map2x, map2y;  // CV_32F maps: rectified pixel -> original pixel
};

// alpha as cv::stereoRectify (0: only valid pixels, 1: all source pixels). CALIB_ZERO_DISPARITY.
// Throws InputError when the models' image sizes differ from each other.
RectificationMaps Rectify(const StereoRig& rig, double alpha = 0.0);

// Remap one image pair.
void RectifyPair(const RectificationMaps& maps, const cv::Mat& left, const cv::Mat& right,
                 cv::Mat* left_rect, cv::Mat* right_rect);

struct RectificationQualityOptions {
  int max_features = 4000;
  double ratio = 0.8;        // Lowe's ratio test
  double coarse_dy_px = 20;  // the only geometric filter: |dy| < coarse bound before refinement
  int refine_window = 21;    // refinement window (px), odd
  double max_refine_shift_px = 2.0;  // refinement moving a point more than this drops the match
  double inlier_dy_px = 5.0;         // RMS is over |dy| < this
  void Check() const;
};

struct DyMatch {
  double x = 0, y = 0;    // left rectified point
  double dx = 0, dy = 0;  // left - right: dx = x_l - x_r (disparity), dy = y_l - y_r
};

struct RectificationQuality {
  std::vector<DyMatch> matches;  // after refinement
  int raw_matches = 0;           // after the ratio test and the coarse bound
  double median_abs_dy_px = 0, rms_dy_px = 0, frac_dy_ge_1px = 0, signed_median_dy_px = 0;
  // dy ~ c0 + c1 xn + c2 yn + c3 xn yn + c4 xn^2 + c5 yn^2, xn, yn in [-1, 1] over the image:
  // the systematic part (tilt: c1/c2, scale: c2) with the noise averaged away.
  std::vector<double> poly;
  double poly_rms_px = 0;  // RMS of the fitted surface over the image (systematic dy)
};

// Matches SIFT features between the rectified images (ratio test, coarse |dy| bound), refines each
// match to sub-pixel precision (ECC alignment of the left window onto the right image; see
// RefineMatch), measures dy. Several pairs accumulate with Add(); Finish() computes the statistics.
class RectificationQualityMeter {
 public:
  explicit RectificationQualityMeter(const RectificationQualityOptions& options = {});
  void Add(const cv::Mat& left_rect, const cv::Mat& right_rect);
  RectificationQuality Finish(cv::Size image_size) const;

 private:
  RectificationQualityOptions options_;
  std::vector<DyMatch> matches_;
  int raw_ = 0;
};

// Sub-pixel refinement of a right point given the left point (ECC, translation, on a window).
// Returns false when tracking fails or moves more than max_shift_px.
bool RefineMatch(const cv::Mat& left, const cv::Mat& right, const cv::Point2f& pl, cv::Point2f* pr,
                 int window, double max_shift_px);

}  // namespace stereocal::eval
