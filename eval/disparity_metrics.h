// Disparity error metrics over masks of ground-truth pixels (docs/evaluation-notes.md, "Disparity
// metrics"): Middlebury bad-N and error quantiles, KITTI D1, avgerr, rms, density. One code path
// for `stereocal eval`, the report and `stereocal regress`.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace stereocal::eval {

// Finished metrics of one mask. NaN where undefined (no ground-truth pixel, no valid estimate).
struct DisparityMetrics {
  long long gt_pixels = 0;     // ground-truth pixels in the mask
  long long valid_pixels = 0;  // of those, with an estimate
  double bad0_5_pct = 0, bad1_pct = 0, bad2_pct = 0, bad3_pct = 0, bad4_pct = 0, d1_pct = 0;
  double avgerr_px = 0, rms_px = 0, a50_px = 0, a90_px = 0, a95_px = 0, a99_px = 0, density_pct = 0;
  // The gated metrics under their JSON keys (DisparityMetricFields order).
  std::vector<std::pair<std::string, double>> Named() const;
};

// One metric: its JSON key in summary.json, regress's baseline and report; its field; whether a
// larger value is better (density) or worse (every error). The one list of the metrics: adding
// one is a field above, its computation in DisparityErrorAccumulator::Finish, a row here, its key
// in docs/schemas/summary.schema.json ($defs/disparity_metric_keys) and, to show it, a column in
// report/make_report.py (docs/architecture.md "Which file to open").
struct DisparityMetricField {
  const char* key;
  double DisparityMetrics::*field;
  bool higher_is_better;
};
const std::vector<DisparityMetricField>& DisparityMetricFields();

// True when a larger value of the metric `key` is better (density); every other metric is an error.
bool HigherIsBetter(const std::string& key);

// Sums several frames of one mask; Finish() computes the metrics.
class DisparityErrorAccumulator {
 public:
  // disparity, gt: CV_32F, NaN = no estimate / no ground truth. mask: CV_8U, nonzero = evaluate;
  // empty = every pixel.
  void Add(const cv::Mat& disparity, const cv::Mat& gt, const cv::Mat& mask = cv::Mat());
  DisparityMetrics Finish() const;

 private:
  long long gt_pixels_ = 0, bad_[5] = {0, 0, 0, 0, 0}, d1_ = 0;
  double sum_abs_ = 0, sum_sq_ = 0;
  std::vector<double> abs_errors_;  // valid pixels only, for the quantiles
};

DisparityMetrics ComputeDisparityMetrics(const cv::Mat& disparity, const cv::Mat& gt,
                                         const cv::Mat& mask = cv::Mat());

// Accumulators by mask name ("all", "nonocc", "textured", "target"), kept in the order first used.
class MaskedDisparityMetrics {
 public:
  void Add(const std::string& mask_name, const cv::Mat& disparity, const cv::Mat& gt,
           const cv::Mat& mask = cv::Mat());
  std::vector<std::pair<std::string, DisparityMetrics>> Finish() const;

 private:
  std::vector<std::pair<std::string, DisparityErrorAccumulator>> masks_;
};

// {KEY: value} with NaN as null; `with_counts` adds gt_pixels and valid_pixels.
nlohmann::json DisparityMetricsJson(const DisparityMetrics& metrics, bool with_counts = false);

struct TextureMaskOptions {
  int window_px = 9;        // local standard deviation over window x window pixels
  double min_std_dn = 4.0;  // sea and sky of the simulator: 1.5-2.3 DN (read noise); facades 3-40
  void Check() const;
};

// Ground-truth pixels the matcher can be asked about: local texture in the rectified left image
// (standard deviation >= min_std_dn), in the columns SGBM searches in full
// (x >= min_disparity + num_disparities), and whose true match lies inside the right image.
// CV_8U, 255 = in.
cv::Mat TexturedMask(const cv::Mat& left_rect, const cv::Mat& gt, int min_disparity,
                     int num_disparities, const TextureMaskOptions& options = {});

// Colour image of |d - gt| (turbo, 0..max_error_px; no ground truth black, no estimate on
// ground truth white).
cv::Mat ColourError(const cv::Mat& disparity, const cv::Mat& gt, double max_error_px);

}  // namespace stereocal::eval
