#include "eval/session_disparity.h"

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/pfm.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

SessionTruthTracks LoadSessionTruthTracks(const Session& session) {
  SessionTruthTracks t;
  const SessionInfo& info = session.info();
  if (!session.HasTruth() || !info.body_from_cam0 ||
      !fs::exists(session.TruthDir() + "/nav_truth.csv"))
    return t;
  t.nav = ReadTruthNav(session.TruthDir() + "/nav_truth.csv");
  t.body_from_cam0 = *info.body_from_cam0;
  for (const auto& name : session.TargetNames()) {
    const std::string path = session.TruthDir() + "/" + name + "_truth.csv";
    const TargetBoatSpec* spec = session.TargetBoat(name);
    if (!spec || !fs::exists(path)) continue;
    t.target_names.push_back(name);
    t.targets.push_back(ReadTruthTarget(path));
    t.sizes_m.push_back(spec->size_m);
  }
  return t;
}

std::optional<cv::Mat> ReadTruthDepth(const Session& session, int64_t t_ns, int width, int height) {
  const std::string path = session.TruthDir() + "/depth/cam0/" + std::to_string(t_ns) + ".pfm";
  if (!fs::exists(path)) return std::nullopt;
  int w = 0, h = 0;
  std::vector<float> z = ReadPfm(path, &w, &h);
  if (w != width || h != height)
    throw FileError(path, "depth map size " + std::to_string(w) + "x" + std::to_string(h) +
                              " differs from the images' " + std::to_string(width) + "x" +
                              std::to_string(height));
  return cv::Mat(h, w, CV_32F, z.data()).clone();
}

namespace {

// Pixels whose true 3D point (camera frame) lies within `margin` of the hull box |x_i| <= h_i in
// the boat frame.
void MarkBox(const cv::Mat& points, const Rigid3& boat_from_cam, const Eigen::Vector3d& half_size,
             double margin, cv::Mat* mask) {
  const Eigen::Vector3d lim = half_size.array() + margin;
  for (int v = 0; v < points.rows; ++v) {
    const cv::Vec3f* p = points.ptr<cv::Vec3f>(v);
    uint8_t* m = mask->ptr<uint8_t>(v);
    for (int u = 0; u < points.cols; ++u) {
      if (!std::isfinite(p[u][2])) continue;
      const Eigen::Vector3d b = boat_from_cam * Eigen::Vector3d(p[u][0], p[u][1], p[u][2]);
      if ((b.array().abs() <= lim.array()).all()) m[u] = 255;
    }
  }
}

}  // namespace

SessionFrameTruth SessionFrameGroundTruth(const RectificationMaps& maps, const StereoRig& test,
                                          const StereoRig& truth, const cv::Mat& truth_depth,
                                          const cv::Mat& left_rect, int64_t t_ns,
                                          const SessionTruthTracks& tracks, const SgbmOptions& sgbm,
                                          const SessionDisparityOptions& o) {
  SessionFrameTruth f;
  const bool with_targets = tracks.nav && !tracks.targets.empty();
  cv::Mat points;
  GroundTruthDisparity(maps, test, truth, truth_depth, &f.gt, &f.gt_dy,
                       with_targets ? &points : nullptr);
  f.textured = TexturedMask(left_rect, f.gt, sgbm.min_disparity, sgbm.num_disparities, o.texture);
  if (with_targets) {
    f.target = cv::Mat::zeros(f.gt.size(), CV_8U);
    for (size_t k = 0; k < tracks.targets.size(); ++k) {
      if (!tracks.nav->Covers(t_ns) || !tracks.targets[k].Covers(t_ns)) continue;
      const Rigid3 nav_from_cam0 = tracks.nav->At(t_ns) * tracks.body_from_cam0;
      const Rigid3 boat_from_cam0 = tracks.targets[k].At(t_ns).Inverse() * nav_from_cam0;
      MarkBox(points, boat_from_cam0, 0.5 * tracks.sizes_m[k], o.target_margin_m, &f.target);
    }
  }
  return f;
}

void AddSessionFrame(MaskedDisparityMetrics* metrics, const cv::Mat& disparity,
                     const SessionFrameTruth& frame) {
  metrics->Add("all", disparity, frame.gt);
  metrics->Add("textured", disparity, frame.gt, frame.textured);
  if (!frame.target.empty()) metrics->Add("target", disparity, frame.gt, frame.target);
}

nlohmann::json MaskedMetricsJson(
    const std::vector<std::pair<std::string, DisparityMetrics>>& metrics, bool with_counts) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [mask, m] : metrics) j[mask] = DisparityMetricsJson(m, with_counts);
  return j;
}

}  // namespace stereocal::eval
