#include "apps/depth_checks.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <utility>

#include "core/error.h"
#include "core/select.h"
#include "eval/rectification.h"

namespace stereocal::apps {

namespace {

// A silhouette whose registration found fewer of its pixels near the GNSS depth is not taken as
// found: the initial calibration's depth there is too far from the GNSS's for the depth-gated
// registration (docs/evaluation-notes.md), or the hull is hidden.
constexpr double kMinRegisteredFraction = 0.25;

// A pair's grey images; `check` names the check in the errors.
void ReadPair(const StereoPairFiles& p, const std::string& check, cv::Mat* left, cv::Mat* right) {
  *left = cv::imread(p.left_path, cv::IMREAD_GRAYSCALE);
  if (left->empty()) throw FileError(p.left_path, "cannot read image (" + check + ")");
  *right = cv::imread(p.right_path, cv::IMREAD_GRAYSCALE);
  if (right->empty()) throw FileError(p.right_path, "cannot read image (" + check + ")");
  if (right->size() != left->size())
    throw FileError(p.right_path, "image size differs from the left image's (" + check + ")");
}

// SGBM's search range: twice the disparity at the fit's near end (so that its points are not at
// the edge of the search), a multiple of 16, 64-256. Nearer points do not enter the fit.
int AutoDisparities(const Rectification& rect, const eval::LidarDepthOptions& lidar) {
  const double near_px = rect.f_px * rect.baseline_m / std::max(lidar.fit_min_m, 1.0);
  return std::clamp(16 * static_cast<int>(std::ceil(2.0 * near_px / 16.0)), 64, 256);
}

// "<what>N frames, A-B m (<where>); the solve never sees the <unseen>".
std::string FitSentence(const std::string& what, int frames, const eval::LidarDepthOptions& fit,
                        const std::string& where, const std::string& unseen) {
  return what + std::to_string(frames) + " frames, " +
         std::to_string(static_cast<int>(fit.fit_min_m)) + "-" +
         std::to_string(static_cast<int>(fit.fit_max_m)) + " m (" + where +
         "); the solve never sees the " + unseen;
}

// A ratio fit as the check's measurement of depth scale and yaw; `no_fit` says why, when none.
selfcal::CheckMeasurement FromFit(const eval::LidarRatioFit& fit, const std::string& no_fit) {
  selfcal::CheckMeasurement m;
  if (!fit.ok) {
    m.depth_scale.note = m.yaw.note = no_fit;
    return m;
  }
  m.depth_scale = {true, "", fit.depth_scale_error_pct, fit.depth_scale_sigma_pct};
  m.yaw = {true, "", fit.yaw_error_deg, fit.yaw_sigma_deg};
  return m;
}

}  // namespace

LidarDepthCheck::LidarDepthCheck(const Session& session, const std::vector<StereoPairFiles>& pairs,
                                 const LidarCheckOptions& options)
    : options_(options) {
  if (options_.sgbm.num_disparities != 0) options_.sgbm.Check();
  options_.lidar.Check();
  std::map<int64_t, std::string> scans;
  for (const LidarScan& scan : session.LidarScans()) scans[scan.timestamp_ns] = scan.path;
  std::vector<StereoPairFiles> with_scan;
  for (const StereoPairFiles& p : pairs)
    if (scans.count(p.t_ns)) with_scan.push_back(p);
  for (const StereoPairFiles& p : SelectEvenly(with_scan, options_.max_frames)) {
    Frame f;
    ReadPair(p, "LiDAR depth check", &f.left, &f.right);
    f.depth_m = Session::LoadLidarDepth(scans.at(p.t_ns));
    if (f.depth_m.size() != f.left.size())
      throw FileError(scans.at(p.t_ns), "LiDAR depth image size differs from the left image's");
    frames_.push_back(std::move(f));
  }
}

std::string LidarDepthCheck::Measures() const {
  return FitSentence(
      "depth scale and yaw against LiDAR: Z_lidar / Z_stereo = s (1 + delta g / d) of SGBM "
      "disparity at the LiDAR points of ",
      frames(), options_.lidar, "eval/depth_lidar.h", "LiDAR");
}

selfcal::CheckMeasurement LidarDepthCheck::Measure(const StereoRig& rig) const {
  const eval::RectificationMaps maps = eval::Rectify(rig);
  eval::SgbmOptions sgbm = options_.sgbm;
  if (sgbm.num_disparities == 0) sgbm.num_disparities = AutoDisparities(maps.rect, options_.lidar);
  eval::LidarDepthAccumulator acc;
  for (const Frame& f : frames_) {
    cv::Mat lr, rr;
    eval::RectifyPair(maps, f.left, f.right, &lr, &rr);
    acc.Add(eval::ComputeDisparity(lr, rr, sgbm),
            eval::MapLidarToRectified(f.depth_m, rig.left, maps.rect), maps.rect);
  }
  const eval::LidarRatioFit fit = acc.Finish(maps.rect, options_.lidar).fit;
  return FromFit(fit, frames_.empty() ? "no pair has a LiDAR scan" : fit.note);
}

TargetCheckOptions::TargetCheckOptions() {
  // A yaw 0.1 deg off is 14 % of depth at 180 m on a 1.8 m rig: still registered on the hull.
  depth.registration_gate = 0.2;
  fit.fit_min_m = 10;
  fit.fit_max_m = 300;
  fit.min_bin_count = 1;
  fit.scale_prior_sigma = 0.01;
}

TargetGnssCheck::TargetGnssCheck(const Session& session, eval::TargetDepthInputs inputs,
                                 const StereoRig& initial, const TargetCheckOptions& options)
    : inputs_(std::move(inputs)),
      body_from_cam0_(session.info().body_from_cam0.value_or(Rigid3{})),
      options_(options) {
  options_.sgbm.Check();
  options_.depth.Check();
  options_.fit.Check();
  std::vector<StereoPairFiles> covered;
  for (const StereoPairFiles& p : session.Pairs()) {
    const bool target = std::any_of(inputs_.targets.begin(), inputs_.targets.end(),
                                    [&](const auto& t) { return t.second.Covers(p.t_ns); });
    if (target && inputs_.nav && inputs_.nav->Covers(p.t_ns)) covered.push_back(p);
  }
  const eval::RectificationMaps maps = eval::Rectify(initial);
  for (const StereoPairFiles& p : SelectEvenly(covered, options_.max_frames)) {
    Frame f;
    f.t_ns = p.t_ns;
    ReadPair(p, "target GNSS check", &f.left, &f.right);
    const cv::Mat disparity = Disparity(maps, f);
    for (size_t k = 0; k < inputs_.targets.size(); ++k) {
      const eval::DepthFrame d = MeasureFrame(maps.rect, disparity, f, k);
      const bool registered =
          d.in_view && d.reason.empty() && d.registered_fraction >= kMinRegisteredFraction;
      f.registration.push_back(registered ? std::optional(cv::Point(d.shift_u, d.shift_v))
                                          : std::nullopt);
    }
    frames_.push_back(std::move(f));
  }
}

cv::Mat TargetGnssCheck::Disparity(const eval::RectificationMaps& maps, const Frame& f) const {
  cv::Mat lr, rr;
  eval::RectifyPair(maps, f.left, f.right, &lr, &rr);
  return eval::ComputeDisparity(lr, rr, options_.sgbm);
}

// Registers the silhouette while the frame has no registration yet (the constructor's pass).
eval::DepthFrame TargetGnssCheck::MeasureFrame(const Rectification& rect, const cv::Mat& disparity,
                                               const Frame& f, size_t target) const {
  const eval::DepthContext ctx{&*inputs_.nav, &inputs_.targets[target].second,
                               inputs_.specs[target], body_from_cam0_};
  const std::optional<cv::Point> shift =
      target < f.registration.size() ? f.registration[target] : std::nullopt;
  return eval::MeasureTargetDepth(ctx, rect, disparity, f.t_ns, options_.depth, shift);
}

std::string TargetGnssCheck::Measures() const {
  return FitSentence(
      "depth scale and yaw against the target boats' GNSS: hull depth from target and own-ship "
      "GNSS over SGBM stereo depth of the hull, Z_gnss / Z_stereo = s (1 + delta g / d) over ",
      frames(), options_.fit, "eval/depth_gnss.h", "target GNSS");
}

// One frame's hull as a row of the ratio fit: its own 1-sigma from the stereo noise (the
// per-frame part), weight 1 (count 1), and the yaw gain of the hull's column.
eval::LidarRatioBin TargetRow(const eval::DepthFrame& d, const Rectification& rect) {
  eval::LidarRatioBin row;
  row.range_min_m = row.range_max_m = row.median_range_m = d.range_m;
  row.count = 1;
  row.median_ratio = d.range_m / d.stereo_range_m;
  row.spread_ratio = d.sigma_z_m / d.range_m;
  const double x = (d.box.x + 0.5 * d.box.width - rect.cx1) / rect.f_px;
  row.mean_yaw_gain = 1.0 + x * x;
  return row;
}

selfcal::CheckMeasurement TargetGnssCheck::Measure(const StereoRig& rig) const {
  const eval::RectificationMaps maps = eval::Rectify(rig);
  const Rectification& rect = maps.rect;
  std::vector<eval::LidarRatioBin> rows;
  double gnss_sq = 0;  // sum of (GNSS 1-sigma / range)^2
  for (const Frame& f : frames_) {
    if (std::none_of(f.registration.begin(), f.registration.end(),
                     [](const auto& r) { return r.has_value(); }))
      continue;
    const cv::Mat disparity = Disparity(maps, f);
    for (size_t k = 0; k < inputs_.targets.size(); ++k) {
      if (!f.registration[k]) continue;
      const eval::DepthFrame d = MeasureFrame(rect, disparity, f, k);
      if (!d.in_view || !d.reason.empty() || !(d.stereo_range_m > 0)) continue;
      rows.push_back(TargetRow(d, rect));
      gnss_sq += std::pow(d.sigma_gnss_m / d.range_m, 2);
    }
  }
  // The GNSS error changes slowly (steps, drift): over a voyage's minutes it is one offset of the
  // ratio rather than noise that averages out, so it widens the scale prior instead of the rows.
  eval::LidarDepthOptions fit_options = options_.fit;
  if (!rows.empty())
    fit_options.scale_prior_sigma =
        std::hypot(fit_options.scale_prior_sigma, std::sqrt(gnss_sq / rows.size()));
  const eval::LidarRatioFit fit =
      eval::FitLidarRatio(rows, rect.f_px, rect.baseline_m, fit_options);
  return FromFit(fit, rows.empty() ? "no frame shows a target boat" : "target GNSS: " + fit.note);
}

selfcal::IndependentChecks SessionDepthChecks(const Session& session,
                                              const LidarCheckOptions& lidar,
                                              const TargetCheckOptions& target,
                                              const std::optional<StereoRig>& initial) {
  selfcal::IndependentChecks checks;
  if (session.HasLidar() && lidar.max_frames > 0)
    checks.push_back(std::make_shared<LidarDepthCheck>(session, session.Pairs(), lidar));
  if (initial && target.max_frames > 0 && session.HasNav() && !session.TargetNames().empty()) {
    eval::TargetDepthInputs inputs = eval::LoadTargetDepthInputs(session);
    for (const std::string& w : inputs.warnings) std::cerr << "selfcal: warning: " << w << "\n";
    if (inputs.unavailable.empty())
      checks.push_back(
          std::make_shared<TargetGnssCheck>(session, std::move(inputs), *initial, target));
  }
  return checks;
}

}  // namespace stereocal::apps
