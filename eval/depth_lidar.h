// Stereo against sparse LiDAR depth (docs/evaluation-notes.md, "Depth against LiDAR"): the LiDAR
// pixels of the stored left image mapped into a calibration's rectified left image, KITTI-style
// disparity metrics on them (D1, bad-N, average error; ground truth f_rect B / Z of that
// calibration), and the ratio Z_lidar / Z_stereo per range bin with the fit
// Z_lidar / Z_stereo = s (1 + delta g / d) that tells a depth scale error (s - 1) from a yaw error
// (delta px of disparity at the image centre = delta / f rad). g = 1 + ((u - cx) / f)^2 is how
// much more a turn about y moves a pixel in column u than at the centre; without it a yaw error
// leaks into s, since the near points of a scene lie farther from the centre than the far ones.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rectify.h"
#include "eval/disparity_metrics.h"

namespace stereocal::eval {

struct LidarDepthOptions {
  // Range bins of the ratio [m]: fine where the fit looks, coarser beyond.
  std::vector<double> bin_edges_m = {0,  5,    7.5, 10,   12.5, 15, 17.5, 20, 22.5, 25, 27.5,
                                     30, 32.5, 35,  37.5, 40,   45, 50,   60, 70,   80};
  // The fit's range: nearer points carry the LiDAR-camera parallax (the two see different
  // surfaces at edges), farther ones too little disparity.
  double fit_min_m = 10, fit_max_m = 40;
  int min_bin_count = 20;  // a bin with fewer points stays out of the fit
  // > 0: a prior s = 1 +- this (a fraction) in the fit. Over a narrow band of ranges s and delta
  // are nearly one parameter; the prior keeps the fit well posed and carries the scale's
  // uncertainty into the yaw's 1-sigma. 0: none (LiDAR: 10-40 m decide both).
  double scale_prior_sigma = 0;
  void Check() const;  // InputError naming the option
};

// LiDAR points in one calibration's rectified left image.
struct RectifiedLidar {
  cv::Mat gt_disparity;  // CV_32F: f B / Z_rect + (cx1 - cx2); NaN where no point
  cv::Mat depth_m;       // CV_32F: depth along the rectified z axis; NaN where no point
  int points = 0;        // points that landed inside the rectified image
};

// Each LiDAR pixel (u, v) with depth Z > 0 along the left camera's z: X = Z * unproject(u, v) with
// the calibration's left model, rotated by R1 and projected by P1 to the nearest rectified pixel;
// where two points meet there, the nearer one is kept (it hides the other).
RectifiedLidar MapLidarToRectified(const cv::Mat& lidar_depth_m, const CameraModel& left,
                                   const Rectification& rect);

struct LidarRatioBin {
  double range_min_m = 0, range_max_m = 0;
  long long count = 0;        // points with a stereo depth
  double median_ratio = 0;    // median Z_lidar / Z_stereo
  double spread_ratio = 0;    // 1.4826 x median absolute deviation of the ratio
  double median_range_m = 0;  // median Z_lidar
  double mean_yaw_gain = 0;   // mean of g = 1 + ((u - cx) / f)^2
};

struct LidarRatioFit {
  bool ok = false;
  std::string note;  // why there is no fit, when not ok
  double range_min_m = 0, range_max_m = 0;
  int bins = 0;
  double s = 0, delta_px = 0;
  double depth_scale_error_pct = 0;  // 100 (s - 1): stereo depth is s times too short
  // The calibration's relative yaw minus the one the LiDAR sees: -delta / f (a calibration
  // whose yaw is short of the truth gives larger disparities, delta > 0).
  double yaw_error_deg = 0;
  double rms_residual = 0;  // of the bin medians about the fit
  // 1-sigma of depth_scale_error_pct and yaw_error_deg: the weighted fit's covariance times pi/2
  // (a median's variance over a mean's) and the variance factor chi^2 / (bins - 2) when above 1
  // (bins scattering more than their counts say: points of one frame are not independent).
  double depth_scale_sigma_pct = 0, yaw_sigma_deg = 0;
  std::string diagnosis;
};

// Weighted least squares of the bins' medians, ratio = s + s delta g / d with d = f B / median
// range and g the bin's mean yaw gain, weights count / spread^2; bins that lie inside [fit_min_m,
// fit_max_m] with at least min_bin_count points; at least 3 such bins.
LidarRatioFit FitLidarRatio(const std::vector<LidarRatioBin>& bins, double f_px, double baseline_m,
                            const LidarDepthOptions& options = {});

struct LidarDepthResult {
  int frames = 0;
  long long points = 0;  // LiDAR points in the rectified images
  DisparityMetrics disparity;
  std::vector<LidarRatioBin> bins;
  LidarRatioFit fit;
};

// Sums the frames of one calibration.
class LidarDepthAccumulator {
 public:
  // `disparity`: SGBM of the rectified pair (NaN = none); `lidar` mapped with the same `rect`.
  void Add(const cv::Mat& disparity, const RectifiedLidar& lidar, const Rectification& rect);
  // Bins per options.bin_edges_m (points outside them count in the metrics only) and the fit.
  LidarDepthResult Finish(const Rectification& rect, const LidarDepthOptions& options = {}) const;
  // Z_lidar, Z_lidar / Z_stereo and the yaw gain of every point with a stereo depth, in the order
  // added.
  const std::vector<double>& ranges_m() const { return range_m_; }
  const std::vector<double>& ratios() const { return ratio_; }
  const std::vector<double>& yaw_gains() const { return yaw_gain_; }

 private:
  DisparityErrorAccumulator metrics_;
  std::vector<double> range_m_, ratio_, yaw_gain_;
  int frames_ = 0;
  long long points_ = 0;
};

// The ratio bins of points (range, ratio, yaw gain) per `edges_m`.
std::vector<LidarRatioBin> BinLidarRatios(const std::vector<double>& ranges_m,
                                          const std::vector<double>& ratios,
                                          const std::vector<double>& yaw_gains,
                                          const std::vector<double>& edges_m);

}  // namespace stereocal::eval
