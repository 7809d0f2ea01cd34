#include "eval/disparity_metrics.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "eval/projection_diff.h"

namespace stereocal::eval {

namespace {
constexpr double kBadThresholdsPx[5] = {0.5, 1, 2, 3, 4};
const double kNan = std::numeric_limits<double>::quiet_NaN();
}  // namespace

const std::vector<DisparityMetricField>& DisparityMetricFields() {
  using M = DisparityMetrics;
  static const std::vector<DisparityMetricField> fields = {
      {"bad0_5_pct", &M::bad0_5_pct, false}, {"bad1_pct", &M::bad1_pct, false},
      {"bad2_pct", &M::bad2_pct, false},     {"bad3_pct", &M::bad3_pct, false},
      {"bad4_pct", &M::bad4_pct, false},     {"avgerr_px", &M::avgerr_px, false},
      {"rms_px", &M::rms_px, false},         {"a50_px", &M::a50_px, false},
      {"a90_px", &M::a90_px, false},         {"a95_px", &M::a95_px, false},
      {"a99_px", &M::a99_px, false},         {"d1_pct", &M::d1_pct, false},
      {"density_pct", &M::density_pct, true}};
  return fields;
}

std::vector<std::pair<std::string, double>> DisparityMetrics::Named() const {
  std::vector<std::pair<std::string, double>> out;
  for (const DisparityMetricField& f : DisparityMetricFields())
    out.emplace_back(f.key, this->*f.field);
  return out;
}

bool HigherIsBetter(const std::string& key) {
  for (const DisparityMetricField& f : DisparityMetricFields())
    if (key == f.key) return f.higher_is_better;
  return false;
}

void DisparityErrorAccumulator::Add(const cv::Mat& disparity, const cv::Mat& gt,
                                    const cv::Mat& mask) {
  CV_Assert(disparity.type() == CV_32F && gt.type() == CV_32F && disparity.size() == gt.size());
  CV_Assert(mask.empty() || (mask.type() == CV_8U && mask.size() == gt.size()));
  for (int y = 0; y < gt.rows; ++y) {
    const float* g = gt.ptr<float>(y);
    const float* d = disparity.ptr<float>(y);
    const uint8_t* m = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < gt.cols; ++x) {
      if (!std::isfinite(g[x]) || (m && !m[x])) continue;
      ++gt_pixels_;
      if (!std::isfinite(d[x])) {  // "all" variant: no estimate on a ground-truth pixel is bad
        for (long long& b : bad_) ++b;
        ++d1_;
        continue;
      }
      const double e = std::abs(static_cast<double>(d[x]) - g[x]);
      abs_errors_.push_back(e);
      sum_abs_ += e;
      sum_sq_ += e * e;
      for (int k = 0; k < 5; ++k)
        if (e > kBadThresholdsPx[k]) ++bad_[k];
      if (e > 3 && e > 0.05 * std::abs(g[x])) ++d1_;
    }
  }
}

DisparityMetrics DisparityErrorAccumulator::Finish() const {
  DisparityMetrics m;
  m.gt_pixels = gt_pixels_;
  m.valid_pixels = static_cast<long long>(abs_errors_.size());
  const double n = static_cast<double>(gt_pixels_), nv = static_cast<double>(m.valid_pixels);
  auto pct = [&](long long count) { return n > 0 ? 100.0 * static_cast<double>(count) / n : kNan; };
  m.bad0_5_pct = pct(bad_[0]);
  m.bad1_pct = pct(bad_[1]);
  m.bad2_pct = pct(bad_[2]);
  m.bad3_pct = pct(bad_[3]);
  m.bad4_pct = pct(bad_[4]);
  m.d1_pct = pct(d1_);
  m.density_pct = pct(m.valid_pixels);
  m.avgerr_px = nv > 0 ? sum_abs_ / nv : kNan;
  m.rms_px = nv > 0 ? std::sqrt(sum_sq_ / nv) : kNan;
  // Middlebury's A-quantiles of |error| over the pixels with an estimate, numpy's linear
  // interpolation (Percentile).
  m.a50_px = Percentile(abs_errors_, 50);
  m.a90_px = Percentile(abs_errors_, 90);
  m.a95_px = Percentile(abs_errors_, 95);
  m.a99_px = Percentile(abs_errors_, 99);
  return m;
}

DisparityMetrics ComputeDisparityMetrics(const cv::Mat& disparity, const cv::Mat& gt,
                                         const cv::Mat& mask) {
  DisparityErrorAccumulator a;
  a.Add(disparity, gt, mask);
  return a.Finish();
}

void MaskedDisparityMetrics::Add(const std::string& mask_name, const cv::Mat& disparity,
                                 const cv::Mat& gt, const cv::Mat& mask) {
  for (auto& [name, acc] : masks_)
    if (name == mask_name) return acc.Add(disparity, gt, mask);
  masks_.emplace_back(mask_name, DisparityErrorAccumulator());
  masks_.back().second.Add(disparity, gt, mask);
}

std::vector<std::pair<std::string, DisparityMetrics>> MaskedDisparityMetrics::Finish() const {
  std::vector<std::pair<std::string, DisparityMetrics>> out;
  for (const auto& [name, acc] : masks_) out.emplace_back(name, acc.Finish());
  return out;
}

nlohmann::json DisparityMetricsJson(const DisparityMetrics& m, bool with_counts) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : m.Named())
    j[key] = std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
  if (with_counts) {
    j["gt_pixels"] = m.gt_pixels;
    j["valid_pixels"] = m.valid_pixels;
  }
  return j;
}

void TextureMaskOptions::Check() const {
  if (window_px < 1 || window_px % 2 == 0)
    throw InputError("texture mask: window_px must be odd and positive");
  if (!(min_std_dn >= 0)) throw InputError("texture mask: min_std_dn must be >= 0");
}

cv::Mat TexturedMask(const cv::Mat& left_rect, const cv::Mat& gt, int min_disparity,
                     int num_disparities, const TextureMaskOptions& o) {
  o.Check();
  CV_Assert(gt.type() == CV_32F && left_rect.size() == gt.size());
  cv::Mat grey;
  if (left_rect.channels() == 3)
    cv::cvtColor(left_rect, grey, cv::COLOR_BGR2GRAY);
  else
    grey = left_rect;
  cv::Mat f, mean, mean_sq;
  grey.convertTo(f, CV_64F);
  const cv::Size win(o.window_px, o.window_px);
  cv::boxFilter(f, mean, CV_64F, win, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(f.mul(f), mean_sq, CV_64F, win, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  const double min_var = o.min_std_dn * o.min_std_dn;
  const int first_column = min_disparity + num_disparities;
  cv::Mat mask = cv::Mat::zeros(gt.size(), CV_8U);
  for (int y = 0; y < gt.rows; ++y) {
    const float* g = gt.ptr<float>(y);
    const double* m = mean.ptr<double>(y);
    const double* m2 = mean_sq.ptr<double>(y);
    uint8_t* out = mask.ptr<uint8_t>(y);
    for (int x = first_column; x < gt.cols; ++x) {
      if (!std::isfinite(g[x]) || x - g[x] < 0 || x - g[x] > gt.cols - 1) continue;
      if (m2[x] - m[x] * m[x] >= min_var) out[x] = 255;
    }
  }
  return mask;
}

cv::Mat ColourError(const cv::Mat& disparity, const cv::Mat& gt, double max_error_px) {
  cv::Mat grey = cv::Mat::zeros(gt.size(), CV_8U), no_gt = cv::Mat::zeros(gt.size(), CV_8U),
          no_estimate = cv::Mat::zeros(gt.size(), CV_8U);
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) {
      const float g = gt.at<float>(y, x), d = disparity.at<float>(y, x);
      if (!std::isfinite(g))
        no_gt.at<uint8_t>(y, x) = 255;
      else if (!std::isfinite(d))
        no_estimate.at<uint8_t>(y, x) = 255;
      else
        grey.at<uint8_t>(y, x) =
            static_cast<uint8_t>(std::clamp(std::abs(d - g) / max_error_px * 255.0, 0.0, 255.0));
    }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), no_gt);
  colour.setTo(cv::Scalar(255, 255, 255), no_estimate);
  return colour;
}

}  // namespace stereocal::eval
