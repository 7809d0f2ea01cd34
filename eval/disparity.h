// SGBM disparity on rectified pairs, ground-truth disparity from truth depth reprojected into the
// rectification under test, and disparity metrics (Middlebury / KITTI definitions).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/camera_model.h"
#include "eval/rectification.h"

namespace stereocal {

// evaluation.md: for 1224 x 1024 at 1.8 m: numDisparities 208-256, blockSize 5, P1 = 8 bs^2,
// P2 = 32 bs^2 (times channels), uniqueness 10, speckle window 100, range 2, disp12MaxDiff 1.
struct SgbmOptions {
  int min_disparity = 0;
  int num_disparities = 256;  // multiple of 16
  int block_size = 5;
  int uniqueness = 10;
  int speckle_window = 100;
  int speckle_range = 2;
  int disp12_max_diff = 1;
  bool three_way = false;     // cv::StereoSGBM::MODE_SGBM_3WAY (faster, about the same quality)
  void Check() const;
};

// Disparity in pixels (CV_32F), NaN where SGBM gives no estimate.
cv::Mat ComputeDisparity(const cv::Mat& left_rect, const cv::Mat& right_rect, const SgbmOptions& options = {});

// Ground truth in the rectification `rect` made from calibration `test`, for a scene whose depth
// along the true left camera's z axis is `truth_depth` (CV_32F in the original left image; +inf or
// NaN where nothing). For each rectified left pixel: the source pixel (rect maps) with the truth
// depth gives the 3D point (true left model), the true rig projects it into the right image, and
// the calibration under test maps that pixel into its rectified right image. Outputs CV_32F maps:
// disparity x_l - x_r and vertical disparity y_l - y_r (the true rectification error), NaN where
// unknown.
void GroundTruthDisparity(const Rectification& rect, const StereoRig& test, const StereoRig& truth,
                          const cv::Mat& truth_depth, cv::Mat* disparity, cv::Mat* dy);

struct DisparityMetrics {
  // Counts, so several frames can be summed before Finish().
  long long gt_pixels = 0, est_valid = 0, bad1 = 0, bad2 = 0, bad3 = 0, d1 = 0;
  double sum_abs = 0, sum_sq = 0;
  // "all" variant (evaluation.md, issue 6): bad-N and D1 count an invalid estimate on a
  // ground-truth pixel as bad; avgerr and rms are over pixels valid in both; density is the valid
  // fraction of ground-truth pixels.
  double bad1_pct = 0, bad2_pct = 0, bad3_pct = 0, avgerr_px = 0, rms_px = 0, density_pct = 0, d1_pct = 0;
  void Add(const cv::Mat& disparity, const cv::Mat& gt);  // both CV_32F, NaN = invalid/unknown
  void Finish();
};

DisparityMetrics ComputeDisparityMetrics(const cv::Mat& disparity, const cv::Mat& gt);

// Colour image of a disparity map (turbo, 0..max_disparity, invalid black).
cv::Mat ColourDisparity(const cv::Mat& disparity, double max_disparity);

}  // namespace stereocal
