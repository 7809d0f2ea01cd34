#include "apps/depth_checks.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/select.h"
#include "eval/rectification.h"

namespace stereocal::apps {

namespace {

cv::Mat ReadGrey(const std::string& path, int width, int height) {
  cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw FileError(path, "cannot read image (LiDAR depth check)");
  if (image.cols != width || image.rows != height)
    throw FileError(path, "image size differs from the left image's (LiDAR depth check)");
  return image;
}

// SGBM's search range: twice the disparity at the fit's near end (so that its points are not at
// the edge of the search), a multiple of 16, 64-256. Nearer points do not enter the fit.
int AutoDisparities(const Rectification& rect, const eval::LidarDepthOptions& lidar) {
  const double near_px = rect.f_px * rect.baseline_m / std::max(lidar.fit_min_m, 1.0);
  return std::clamp(16 * static_cast<int>(std::ceil(2.0 * near_px / 16.0)), 64, 256);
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
    f.left = cv::imread(p.left_path, cv::IMREAD_GRAYSCALE);
    if (f.left.empty()) throw FileError(p.left_path, "cannot read image (LiDAR depth check)");
    f.right = ReadGrey(p.right_path, f.left.cols, f.left.rows);
    f.depth_m = Session::LoadLidarDepth(scans.at(p.t_ns));
    if (f.depth_m.size() != f.left.size())
      throw FileError(scans.at(p.t_ns), "LiDAR depth image size differs from the left image's");
    frames_.push_back(std::move(f));
  }
}

std::string LidarDepthCheck::Measures() const {
  return "depth scale and yaw against LiDAR: Z_lidar / Z_stereo = s (1 + delta g / d) of SGBM "
         "disparity at the LiDAR points of " +
         std::to_string(frames()) + " frames, " +
         std::to_string(static_cast<int>(options_.lidar.fit_min_m)) + "-" +
         std::to_string(static_cast<int>(options_.lidar.fit_max_m)) +
         " m (eval/depth_lidar.h); the solve never sees the LiDAR";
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
  selfcal::CheckMeasurement m;
  if (!fit.ok) {
    m.depth_scale.note = m.yaw.note = frames_.empty() ? "no pair has a LiDAR scan" : fit.note;
    return m;
  }
  m.depth_scale = {true, "", fit.depth_scale_error_pct, fit.depth_scale_sigma_pct};
  m.yaw = {true, "", fit.yaw_error_deg, fit.yaw_sigma_deg};
  return m;
}

selfcal::IndependentChecks SessionDepthChecks(const Session& session,
                                              const LidarCheckOptions& options) {
  selfcal::IndependentChecks checks;
  if (session.HasLidar() && options.max_frames > 0)
    checks.push_back(std::make_shared<LidarDepthCheck>(session, session.Pairs(), options));
  return checks;
}

}  // namespace stereocal::apps
