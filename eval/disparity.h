// SGBM disparity on rectified pairs, ground-truth disparity from truth depth reprojected into the
// rectification under test (metrics: eval/disparity_metrics.h).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/camera_model.h"
#include "eval/disparity_metrics.h"  // the metrics of these maps (ComputeDisparityMetrics)
#include "eval/rectification.h"

namespace stereocal::eval {

// docs/evaluation-notes.md: for 1224 x 1024 at 1.8 m: numDisparities 208-256, blockSize 5, P1 = 8
// bs^2, P2 = 32 bs^2 (times channels), uniqueness 10, speckle window 100, range 2, disp12MaxDiff 1.
struct SgbmOptions {
  int min_disparity = 0;
  int num_disparities = 256;  // multiple of 16
  int block_size = 5;
  int uniqueness = 10;
  int speckle_window = 100;
  int speckle_range = 2;
  int disp12_max_diff = 1;
  int p1 = 0, p2 = 0;         // 0: 8 and 32 x channels x block_size^2 (OpenCV's recommendation)
  int pre_filter_cap = 0;     // OpenCV's default
  std::string mode = "sgbm";  // sgbm | sgbm_3way | hh | hh4 (cv::StereoSGBM::MODE_*)
  void Check() const;         // InputError naming the sgbm key
};

// Disparity in pixels (CV_32F), NaN where SGBM gives no estimate.
cv::Mat ComputeDisparity(const cv::Mat& left_rect, const cv::Mat& right_rect,
                         const SgbmOptions& options = {});

// Ground truth in the rectification `maps` made from calibration `test`, for a scene whose depth
// along the true left camera's z axis is `truth_depth` (CV_32F in the original left image; +inf or
// NaN where nothing). For each rectified left pixel: the source pixel (rect maps) with the truth
// depth gives the 3D point (true left model), the true rig projects it into the right image, and
// the calibration under test maps that pixel into its rectified right image. Outputs CV_32F maps:
// disparity x_l - x_r and vertical disparity y_l - y_r (the true rectification error), NaN where
// unknown. `points` (optional, CV_32FC3): the true 3D point of each pixel in the true left camera
// frame (NaN where unknown), e.g. to find the pixels that see a known object.
void GroundTruthDisparity(const RectificationMaps& maps, const StereoRig& test,
                          const StereoRig& truth, const cv::Mat& truth_depth, cv::Mat* disparity,
                          cv::Mat* dy, cv::Mat* points = nullptr);

// A CV_32F map as PFM (core's WritePfm: little endian, rows bottom-up), written atomically;
// FileError naming the file.
void WritePfmMat(const std::string& path, const cv::Mat& m);

// Colour image of a disparity map (turbo, 0..max_disparity, invalid black).
cv::Mat ColourDisparity(const cv::Mat& disparity, double max_disparity);

}  // namespace stereocal::eval
