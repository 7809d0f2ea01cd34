#include "eval/depth_lidar.h"

#include <Eigen/Dense>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "eval/projection_diff.h"

namespace stereocal::eval {

namespace {

const float kNanF = std::numeric_limits<float>::quiet_NaN();
constexpr double kDegPerRad = 180.0 / M_PI;
// 1.4826 x MAD estimates a Gaussian's sigma.
constexpr double kMadToSigma = 1.4826;
// Floor of a bin's spread in the weights: a bin of identical ratios must not take all the weight.
constexpr double kMinSpread = 1e-4;
constexpr int kMinFitBins = 3;

std::string Signed(double v, int precision) {
  std::ostringstream o;
  o << std::showpos << std::fixed << std::setprecision(precision) << v;
  return o.str();
}

std::string Diagnosis(const LidarRatioFit& f, double f_px, double baseline_m) {
  const double mid_m = 0.5 * (f.range_min_m + f.range_max_m);
  const double yaw_pct = 100.0 * f.delta_px / (f_px * baseline_m / mid_m);
  const std::string yaw = "a yaw error of " + Signed(f.yaw_error_deg, 4) + " deg (delta " +
                          Signed(f.delta_px, 3) + " px, " + Signed(yaw_pct, 2) + " % of depth at " +
                          std::to_string(std::lround(mid_m)) + " m)";
  const std::string scale =
      "a focal-length or baseline scale error (s - 1 = " + Signed(f.depth_scale_error_pct, 3) +
      " %)";
  if (std::abs(f.depth_scale_error_pct) >= std::abs(yaw_pct))
    return "mostly a constant ratio: " + scale + "; its change with range is " + yaw;
  return "mostly a ratio that changes with range: " + yaw + "; the constant part is " + scale;
}

// The 1-sigmas of the fit (depth_lidar.h) from the normal matrix of (s, s delta).
void SetFitSigmas(const Eigen::Matrix2d& normal, const std::vector<const LidarRatioBin*>& used,
                  const Eigen::Vector2d& p, double f_px, double baseline_m, LidarRatioFit* fit) {
  double chi2 = 0;
  for (const LidarRatioBin* b : used) {
    const double x = b->mean_yaw_gain * b->median_range_m / (f_px * baseline_m);
    const double w =
        static_cast<double>(b->count) / std::pow(std::max(b->spread_ratio, kMinSpread), 2);
    chi2 += w * std::pow(b->median_ratio - p[0] - p[1] * x, 2);
  }
  const double dof = static_cast<double>(used.size()) - 2.0;
  const double variance_factor = dof > 0 ? std::max(1.0, chi2 / dof) : 1.0;
  const Eigen::Matrix2d cov = normal.inverse() * (M_PI / 2.0) * variance_factor;
  // delta = p1 / p0: its gradient in (p0, p1).
  const Eigen::Vector2d d_delta(-p[1] / (p[0] * p[0]), 1.0 / p[0]);
  fit->depth_scale_sigma_pct = 100.0 * std::sqrt(cov(0, 0));
  fit->yaw_sigma_deg = std::sqrt(d_delta.dot(cov * d_delta)) / f_px * kDegPerRad;
}

}  // namespace

void LidarDepthOptions::Check() const {
  if (bin_edges_m.size() < 2) throw InputError("lidar depth: bin_edges_m needs at least 2 edges");
  for (size_t i = 0; i < bin_edges_m.size(); ++i)
    if (!std::isfinite(bin_edges_m[i]) || bin_edges_m[i] < 0 ||
        (i > 0 && bin_edges_m[i] <= bin_edges_m[i - 1]))
      throw InputError("lidar depth: bin_edges_m must be finite, >= 0 and increasing");
  if (!(fit_min_m >= 0 && fit_max_m > fit_min_m && std::isfinite(fit_max_m)))
    throw InputError("lidar depth: the fit range needs 0 <= fit_min_m < fit_max_m");
  if (min_bin_count < 1) throw InputError("lidar depth: min_bin_count must be >= 1");
  if (!(scale_prior_sigma >= 0 && std::isfinite(scale_prior_sigma)))
    throw InputError("lidar depth: scale_prior_sigma must be finite and >= 0");
}

RectifiedLidar MapLidarToRectified(const cv::Mat& lidar_depth_m, const CameraModel& left,
                                   const Rectification& rect) {
  CV_Assert(lidar_depth_m.type() == CV_32F);
  RectifiedLidar out;
  out.gt_disparity = cv::Mat(rect.height, rect.width, CV_32F, cv::Scalar(kNanF));
  out.depth_m = cv::Mat(rect.height, rect.width, CV_32F, cv::Scalar(kNanF));
  const double disparity_offset = rect.cx1 - rect.cx2;
  for (int v = 0; v < lidar_depth_m.rows; ++v) {
    const float* z = lidar_depth_m.ptr<float>(v);
    for (int u = 0; u < lidar_depth_m.cols; ++u) {
      Eigen::Vector3d ray;
      if (!(z[u] > 0 && std::isfinite(z[u])) || !left.Unproject(Eigen::Vector2d(u, v), &ray))
        continue;
      const Eigen::Vector3d p = rect.R1 * (ray * static_cast<double>(z[u]));
      if (p.z() <= 0) continue;
      const Eigen::Vector3d q = rect.P1 * p.homogeneous();
      const int ur = static_cast<int>(std::lround(q.x() / q.z()));
      const int vr = static_cast<int>(std::lround(q.y() / q.z()));
      if (ur < 0 || vr < 0 || ur >= rect.width || vr >= rect.height) continue;
      float& depth = out.depth_m.at<float>(vr, ur);
      if (std::isfinite(depth)) {
        if (depth <= p.z()) continue;
      } else {
        ++out.points;
      }
      depth = static_cast<float>(p.z());
      out.gt_disparity.at<float>(vr, ur) =
          static_cast<float>(rect.f_px * rect.baseline_m / p.z() + disparity_offset);
    }
  }
  return out;
}

void LidarDepthAccumulator::Add(const cv::Mat& disparity, const RectifiedLidar& lidar,
                                const Rectification& rect) {
  metrics_.Add(disparity, lidar.gt_disparity);
  ++frames_;
  points_ += lidar.points;
  for (int v = 0; v < disparity.rows; ++v) {
    const float* d = disparity.ptr<float>(v);
    const float* z = lidar.depth_m.ptr<float>(v);
    for (int u = 0; u < disparity.cols; ++u) {
      if (!std::isfinite(z[u]) || !std::isfinite(d[u])) continue;
      const double z_stereo = rect.DepthFromDisparity(d[u]);
      if (!(z_stereo > 0) || !std::isfinite(z_stereo)) continue;
      const double column = (u - rect.cx1) / rect.f_px;
      range_m_.push_back(z[u]);
      ratio_.push_back(z[u] / z_stereo);
      yaw_gain_.push_back(1 + column * column);
    }
  }
}

std::vector<LidarRatioBin> BinLidarRatios(const std::vector<double>& ranges_m,
                                          const std::vector<double>& ratios,
                                          const std::vector<double>& yaw_gains,
                                          const std::vector<double>& edges_m) {
  std::vector<LidarRatioBin> bins;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t k = 0; k + 1 < edges_m.size(); ++k) {
    std::vector<double> r, z;
    double sum_gain = 0;
    for (size_t i = 0; i < ranges_m.size(); ++i)
      if (ranges_m[i] >= edges_m[k] && ranges_m[i] < edges_m[k + 1]) {
        r.push_back(ratios[i]);
        z.push_back(ranges_m[i]);
        sum_gain += yaw_gains[i];
      }
    LidarRatioBin b{edges_m[k], edges_m[k + 1], static_cast<long long>(r.size()), nan, nan, nan,
                    nan};
    if (!r.empty()) {
      b.mean_yaw_gain = sum_gain / static_cast<double>(r.size());
      b.median_ratio = Percentile(r, 50);
      for (double& x : r) x = std::abs(x - b.median_ratio);
      b.spread_ratio = kMadToSigma * Percentile(r, 50);
      b.median_range_m = Percentile(z, 50);
    }
    bins.push_back(b);
  }
  return bins;
}

LidarRatioFit FitLidarRatio(const std::vector<LidarRatioBin>& bins, double f_px, double baseline_m,
                            const LidarDepthOptions& o) {
  LidarRatioFit fit;
  fit.range_min_m = o.fit_min_m;
  fit.range_max_m = o.fit_max_m;
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  std::vector<const LidarRatioBin*> used;
  for (const LidarRatioBin& b : bins) {
    if (b.range_min_m < o.fit_min_m || b.range_max_m > o.fit_max_m || b.count < o.min_bin_count)
      continue;
    // ratio = s + (s delta) x with x = g / d = g Z / (f B): linear in (s, s delta).
    const Eigen::Vector2d a(1.0, b.mean_yaw_gain * b.median_range_m / (f_px * baseline_m));
    const double w =
        static_cast<double>(b.count) / std::pow(std::max(b.spread_ratio, kMinSpread), 2);
    normal += w * a * a.transpose();
    rhs += w * b.median_ratio * a;
    used.push_back(&b);
  }
  if (o.scale_prior_sigma > 0) {
    const double w = 1.0 / (o.scale_prior_sigma * o.scale_prior_sigma);
    normal(0, 0) += w;
    rhs[0] += w;
  }
  fit.bins = static_cast<int>(used.size());
  if (fit.bins < kMinFitBins) {
    fit.note = "fewer than 3 range bins with " + std::to_string(o.min_bin_count) +
               " points or more inside the fit range";
    return fit;
  }
  const Eigen::Vector2d p = normal.ldlt().solve(rhs);
  fit.ok = true;
  fit.s = p[0];
  fit.delta_px = p[1] / p[0];
  fit.depth_scale_error_pct = 100.0 * (fit.s - 1.0);
  fit.yaw_error_deg = -fit.delta_px / f_px * kDegPerRad;
  double sum_sq = 0;
  for (const LidarRatioBin* b : used) {
    const double model = p[0] + p[1] * b->mean_yaw_gain * b->median_range_m / (f_px * baseline_m);
    sum_sq += std::pow(b->median_ratio - model, 2);
  }
  fit.rms_residual = std::sqrt(sum_sq / fit.bins);
  SetFitSigmas(normal, used, p, f_px, baseline_m, &fit);
  fit.diagnosis = Diagnosis(fit, f_px, baseline_m);
  return fit;
}

LidarDepthResult LidarDepthAccumulator::Finish(const Rectification& rect,
                                               const LidarDepthOptions& o) const {
  o.Check();
  LidarDepthResult r;
  r.frames = frames_;
  r.points = points_;
  r.disparity = metrics_.Finish();
  r.bins = BinLidarRatios(range_m_, ratio_, yaw_gain_, o.bin_edges_m);
  r.fit = FitLidarRatio(r.bins, rect.f_px, rect.baseline_m, o);
  return r;
}

}  // namespace stereocal::eval
