#include "sim/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/yaml_reader.h"
#include "sim/scenario_internal.h"

namespace stereocal::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
// libapriltag's tag36h11 has this many codes (ids 0 .. 586).
constexpr int kTag36h11Codes = 587;
// Seeds are small non-negative ints (texture and boat generators add small offsets to them).
constexpr int kMaxSeed = 1 << 30;
// start_unix_s up to the year 2096: start_ns stays far inside int64.
constexpr long long kMaxStartUnixS = 4'000'000'000LL;
constexpr long long kNsPerS = 1'000'000'000LL;
// Sea sessions' default rig change since the onshore calibration (docs/scenario-format.md).
constexpr double kSeaRightYawDeg = 0.05, kSeaRightFocalScale = 1.003;
// An apriltag-grid board without sizes: 6 x 3 tags of 0.4 m (BoardSpec's are the chessboard's).
constexpr int kTagGridDefaultCols = 6, kTagGridDefaultRows = 3;
constexpr double kTagGridDefaultTagM = 0.4;
// Squares or tags per board side: more would not be resolved by any preset rig.
constexpr double kMaxBoardCells = 200;

using Node = ::stereocal::YamlNode;

ErrorModel ReadErrorModel(const Node& n, ErrorModel m) {
  n.ExpectMap({"gm_sigma", "gm_tau_s", "white"});
  n.GetNonNegative("gm_sigma", &m.gm_sigma);
  n.Get("gm_tau_s", &m.gm_tau_s, 0, 1e7, true);
  n.GetNonNegative("white", &m.white);
  return m;
}

Rigid3 ReadPose(const Node& n) {
  n.ExpectMap({"t_m", "rpy_deg"});
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  n.Get("t_m", &t);
  n.Get("rpy_deg", &rpy);
  return Rigid3::FromRollPitchYaw(rpy[0] * kDeg, rpy[1] * kDeg, rpy[2] * kDeg, t);
}

std::vector<double> ReadIntrinsics(const Node& n, LensModel lens) {
  n.ExpectMap({"intrinsics"});
  if (!n.Has("intrinsics")) n.Fail("intrinsics missing");
  auto v = n["intrinsics"].Doubles(NumIntrinsics(lens));
  if (!(v[0] > 0 && v[1] > 0)) n["intrinsics"].Fail("focal lengths must be positive");
  return v;
}

RigSpec ReadRig(const Node& n) {
  n.ExpectMap({"name", "width", "height", "lens_model", "left", "right", "baseline_m",
               "relative_yaw_deg", "relative_pitch_deg", "relative_roll_deg", "body_from_cam0"});
  RigSpec r;
  n.Get("name", &r.name);
  n.Get("width", &r.width, 16, 20000);
  n.Get("height", &r.height, 16, 20000);
  if (n.Has("lens_model")) {
    const auto m = LensModelFromName(n["lens_model"].String());
    if (!m) n["lens_model"].Fail("unknown lens model '" + n["lens_model"].String() + "'");
    r.lens = *m;
  }
  if (!n.Has("left") || !n.Has("right")) n.Fail("left and right cameras are required");
  r.left = ReadIntrinsics(n["left"], r.lens);
  r.right = ReadIntrinsics(n["right"], r.lens);
  n.Get("baseline_m", &r.baseline_m, 0, 100, true);
  n.Get("relative_yaw_deg", &r.relative_yaw_deg, -45, 45);
  n.Get("relative_pitch_deg", &r.relative_pitch_deg, -45, 45);
  n.Get("relative_roll_deg", &r.relative_roll_deg, -45, 45);
  if (n.Has("body_from_cam0")) r.body_from_cam0 = ReadPose(n["body_from_cam0"]);
  for (const auto* cam : {&r.left, &r.right}) {
    try {
      CameraModel(r.lens, *cam, r.width, r.height).Check();
    } catch (const std::invalid_argument& e) {
      n.Fail(e.what());
    }
  }
  return r;
}

std::vector<BoxSpec> ReadBoxes(const Node& n) {
  std::vector<BoxSpec> boxes;
  const std::set<std::string> textures = {"facade", "concrete", "container",
                                          "hull",   "asphalt",  "foliage"};
  for (size_t i = 0; i < n.SeqSize(); ++i) {
    const Node b = n.At(i);
    b.ExpectMap({"center_ned_m", "size_m", "yaw_deg", "texture", "texel_m", "seed"});
    BoxSpec s;
    if (!b.Has("center_ned_m") || !b.Has("size_m")) b.Fail("center_ned_m and size_m are required");
    s.center_ned_m = b["center_ned_m"].Vec3();
    b.GetPositive("size_m", &s.size_m);
    b.Get("yaw_deg", &s.yaw_deg);
    b.Get("texture", &s.texture);
    if (!textures.count(s.texture)) b["texture"].Fail("unknown texture '" + s.texture + "'");
    b.Get("texel_m", &s.texel_m, 0.001, 10);
    s.seed = static_cast<int>(i) + 1;
    b.Get("seed", &s.seed, 0, kMaxSeed);
    boxes.push_back(s);
  }
  return boxes;
}

std::vector<TagBoardSpec> ReadTagBoards(const Node& n) {
  std::vector<TagBoardSpec> boards;
  for (size_t i = 0; i < n.SeqSize(); ++i) {
    const Node b = n.At(i);
    b.ExpectMap({"center_ned_m", "facing_deg", "tags", "tag_size_m", "gap_m", "first_id"});
    TagBoardSpec s;
    if (!b.Has("center_ned_m")) b.Fail("center_ned_m is required");
    s.center_ned_m = b["center_ned_m"].Vec3();
    b.Get("facing_deg", &s.facing_deg);
    if (b.Has("tags")) {
      const auto t = b["tags"].Doubles(2);
      if (t[0] < 1 || t[1] < 1 || t[0] != std::floor(t[0]) || t[1] != std::floor(t[1]))
        b["tags"].Fail("expected two positive integers");
      s.cols = static_cast<int>(t[0]);
      s.rows = static_cast<int>(t[1]);
    }
    b.Get("tag_size_m", &s.tag_size_m, 0, 100, true);
    b.Get("gap_m", &s.gap_m, 0, 100);
    b.Get("first_id", &s.first_id, 0, kTag36h11Codes - 1);
    if (s.first_id + s.cols * s.rows > kTag36h11Codes)
      b.Fail("tag ids exceed tag36h11's 587 codes");
    boards.push_back(s);
  }
  return boards;
}

BoardSpec ReadBoard(const Node& n) {
  n.ExpectMap(
      {"type", "squares", "tags", "square_m", "tag_size_m", "tag_spacing", "border_m", "first_id"});
  BoardSpec b;
  n.Get("type", &b.type);
  if (b.type != "chessboard" && b.type != "apriltag-grid")
    n["type"].Fail("must be chessboard or apriltag-grid");
  const char* count_key = b.type == "chessboard" ? "squares" : "tags";
  if (b.type == "apriltag-grid") {
    b.cols = kTagGridDefaultCols;
    b.rows = kTagGridDefaultRows;
    b.square_m = kTagGridDefaultTagM;
  }
  if (n.Has(count_key)) {
    const auto c = n[count_key].Doubles(2);
    if (c[0] < 1 || c[1] < 1 || c[0] != std::floor(c[0]) || c[1] != std::floor(c[1]) ||
        c[0] > kMaxBoardCells || c[1] > kMaxBoardCells)
      n[count_key].Fail("expected two positive integers");
    b.cols = static_cast<int>(c[0]);
    b.rows = static_cast<int>(c[1]);
  }
  if (b.type == "chessboard" && (b.cols < 3 || b.rows < 3))
    n[count_key].Fail("need at least 3 x 3 squares");
  n.Get(b.type == "chessboard" ? "square_m" : "tag_size_m", &b.square_m, 0, 10, true);
  n.Get("tag_spacing", &b.tag_spacing, 0, 10);
  n.Get("border_m", &b.border_m, 0, 10);
  n.Get("first_id", &b.first_id, 0, kTag36h11Codes - 1);
  if (b.type == "apriltag-grid" && b.first_id + b.cols * b.rows > kTag36h11Codes)
    n.Fail("tag ids exceed tag36h11's 587 codes");
  return b;
}

std::vector<std::string> PresetDirs(const std::string& exe_path) {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("STEREOCAL_SCENARIOS")) dirs.push_back(env);
  if (!exe_path.empty()) {
    std::error_code ec;
    const auto exe = std::filesystem::weakly_canonical(exe_path, ec);
    if (!ec) {
      dirs.push_back((exe.parent_path() / ".." / ".." / "scenarios").string());
      dirs.push_back((exe.parent_path() / ".." / "scenarios").string());
      dirs.push_back((exe.parent_path() / ".." / "share" / "stereocal" / "scenarios").string());
    }
  }
#ifdef STEREOCAL_SOURCE_DIR
  dirs.push_back(std::string(STEREOCAL_SOURCE_DIR) + "/scenarios");
#endif
  return dirs;
}

}  // namespace

Rigid3 RightFromLeft(double baseline_m, double relative_yaw_deg, double relative_pitch_deg,
                     double relative_roll_deg) {
  // The rig bar is the x axis of a bar frame; each camera is turned by half the relative yaw
  // towards the other (toe-in), i.e. bar_from_left = Ry(+yaw/2), bar_from_right = Ry(-yaw/2)
  // (camera frame: Ry(a) turns z towards +x). Relative pitch/roll are given to the right camera.
  const double half = 0.5 * relative_yaw_deg * kDeg;
  const Eigen::Matrix3d bar_from_left_R =
      Eigen::AngleAxisd(half, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d bar_from_right_R =
      (Eigen::AngleAxisd(-half, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(relative_pitch_deg * kDeg, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(relative_roll_deg * kDeg, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Rigid3 bar_from_left(bar_from_left_R, Eigen::Vector3d::Zero());
  const Rigid3 bar_from_right(bar_from_right_R, Eigen::Vector3d(baseline_m, 0, 0));
  return bar_from_right.Inverse() * bar_from_left;
}

StereoRig Scenario::TrueRig() const {
  StereoRig out;
  std::vector<double> l = rig.left, r = rig.right;
  l[0] *= perturbation.left_focal_scale;
  l[1] *= perturbation.left_focal_scale;
  r[0] *= perturbation.right_focal_scale;
  r[1] *= perturbation.right_focal_scale;
  out.left = CameraModel(rig.lens, l, rig.width, rig.height);
  out.right = CameraModel(rig.lens, r, rig.width, rig.height);
  // The perturbation turns the right camera about its own axes (remounting).
  const Rigid3 base = RightFromLeft(rig.baseline_m, rig.relative_yaw_deg, rig.relative_pitch_deg,
                                    rig.relative_roll_deg);
  // Positive right_yaw_deg increases the toe-in (right camera turned further towards -x).
  const Eigen::Matrix3d d =
      (Eigen::AngleAxisd(perturbation.right_yaw_deg * kDeg, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(-perturbation.right_pitch_deg * kDeg, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(-perturbation.right_roll_deg * kDeg, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  out.right_from_left = Rigid3(Eigen::Matrix3d(d * base.RotationMatrix()), d * base.translation);
  return out;
}

namespace {
double LerpHeadingFromCourse(const Trajectory& tr, size_t i) {
  const auto& w = tr.waypoints;
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  if (i + 1 < w.size())
    d = w[i + 1].ned_m - w[i].ned_m;
  else if (i > 0)
    d = w[i].ned_m - w[i - 1].ned_m;
  if (d.head<2>().norm() < 1e-9) return 0;
  return std::atan2(d.y(), d.x());
}
}  // namespace

Eigen::Vector3d Trajectory::Position(double t) const {
  const auto& w = waypoints;
  if (w.size() == 1 || t <= w.front().t_s) return w.front().ned_m;
  if (t >= w.back().t_s) return w.back().ned_m;
  size_t i = 0;
  while (i + 2 < w.size() && t > w[i + 1].t_s) ++i;
  const double a = (t - w[i].t_s) / (w[i + 1].t_s - w[i].t_s);
  return (1 - a) * w[i].ned_m + a * w[i + 1].ned_m;
}

double Trajectory::Heading(double t) const {
  const auto& w = waypoints;
  auto yaw_at = [&](size_t i) {
    return w[i].yaw_deg ? *w[i].yaw_deg * kDeg : LerpHeadingFromCourse(*this, i);
  };
  if (w.size() == 1 || t <= w.front().t_s) return yaw_at(0);
  if (t >= w.back().t_s) return yaw_at(w.size() - 1);
  size_t i = 0;
  while (i + 2 < w.size() && t > w[i + 1].t_s) ++i;
  const double a = (t - w[i].t_s) / (w[i + 1].t_s - w[i].t_s);
  // Without explicit yaw the heading of a segment is its course (constant per segment).
  if (!w[i].yaw_deg && !w[i + 1].yaw_deg) return LerpHeadingFromCourse(*this, i);
  const double y0 = yaw_at(i);
  double dy = yaw_at(i + 1) - y0;
  dy = std::remainder(dy, 2 * M_PI);
  return y0 + a * dy;
}

Rigid3 Trajectory::NavFromBody(double t) const {
  Eigen::Vector3d p = Position(t);
  const double roll = roll_amp_deg * kDeg * std::sin(2 * M_PI * t / roll_period_s);
  const double pitch = pitch_amp_deg * kDeg * std::sin(2 * M_PI * t / pitch_period_s + 1.1);
  const double yaw = Heading(t) + yaw_amp_deg * kDeg * std::sin(2 * M_PI * t / yaw_period_s + 0.4);
  p.z() += heave_amp_m * std::sin(2 * M_PI * t / heave_period_s + 2.3);
  return Rigid3::FromRollPitchYaw(roll, pitch, yaw, p);
}

namespace internal {

Trajectory ReadTrajectory(const Node& n) {
  n.ExpectMap({"waypoints", "roll_amp_deg", "roll_period_s", "pitch_amp_deg", "pitch_period_s",
               "heave_amp_m", "heave_period_s", "yaw_amp_deg", "yaw_period_s"});
  Trajectory t;
  if (!n.Has("waypoints")) n.Fail("waypoints missing");
  const Node w = n["waypoints"];
  const size_t count = w.SeqSize();
  if (count == 0) w.Fail("needs at least one waypoint");
  for (size_t i = 0; i < count; ++i) {
    const Node p = w.At(i);
    p.ExpectMap({"t_s", "ned_m", "yaw_deg"});
    if (!p.Has("t_s") || !p.Has("ned_m")) p.Fail("t_s and ned_m are required");
    Waypoint wp;
    wp.t_s = p["t_s"].Double();
    wp.ned_m = p["ned_m"].Vec3();
    if (p.Has("yaw_deg")) wp.yaw_deg = p["yaw_deg"].Double();
    if (!t.waypoints.empty() && !(wp.t_s > t.waypoints.back().t_s))
      p["t_s"].Fail("waypoint times must be strictly increasing");
    t.waypoints.push_back(wp);
  }
  n.Get("roll_amp_deg", &t.roll_amp_deg, 0, 30);
  n.Get("roll_period_s", &t.roll_period_s, 0, 1e4, true);
  n.Get("pitch_amp_deg", &t.pitch_amp_deg, 0, 30);
  n.Get("pitch_period_s", &t.pitch_period_s, 0, 1e4, true);
  n.Get("heave_amp_m", &t.heave_amp_m, 0, 10);
  n.Get("heave_period_s", &t.heave_period_s, 0, 1e4, true);
  n.Get("yaw_amp_deg", &t.yaw_amp_deg, 0, 30);
  n.Get("yaw_period_s", &t.yaw_period_s, 0, 1e4, true);
  return t;
}

// The rig: a file name (relative to the scenario file) holding {rig: ...}, or an inline map.
RigSpec ReadRigReference(const Node& n, const std::string& scenario_path) {
  if (!n.IsScalar()) return ReadRig(n);
  std::filesystem::path rp = n.String();
  if (rp.is_relative()) rp = std::filesystem::path(scenario_path).parent_path() / rp;
  const Node rn = LoadYamlFile(rp.string());
  rn.ExpectMap({"rig"});
  if (!rn.Has("rig")) rn.Fail("rig missing");
  return ReadRig(rn["rig"]);
}

TimingSpec ReadTiming(const Node& t, TimingSpec timing) {
  t.ExpectMap({"start_unix_s", "frame_rate_hz", "frames", "nav_rate_hz", "nav_clock_offset_ms",
               "right_delay_ms", "right_exposure_delay_ms", "margin_s", "target_rate_hz",
               "frame_jitter_ms", "right_stamp_jitter_ms", "right_exposure_jitter_ms"});
  if (t.Has("start_unix_s")) {
    const long long v = t["start_unix_s"].Int();
    if (v < 0 || v > kMaxStartUnixS) t["start_unix_s"].Fail("out of range [0, 4e9]");
    timing.start_ns = v * kNsPerS;
  }
  t.Get("frame_rate_hz", &timing.frame_rate_hz, 0, 1000, true);
  t.Get("frames", &timing.frames, 1, 100000);
  t.Get("nav_rate_hz", &timing.nav_rate_hz, 0, 1000, true);
  t.Get("target_rate_hz", &timing.target_rate_hz, 0, 1000, true);
  t.Get("nav_clock_offset_ms", &timing.nav_clock_offset_ms, -1000, 1000);
  t.Get("right_delay_ms", &timing.right_delay_ms, -100, 100);
  t.Get("right_exposure_delay_ms", &timing.right_exposure_delay_ms, -100, 100);
  t.Get("margin_s", &timing.margin_s, 0, 3600);
  t.Get("frame_jitter_ms", &timing.frame_jitter_ms, 0, 1000);
  t.Get("right_stamp_jitter_ms", &timing.right_stamp_jitter_ms, 0, 100);
  t.Get("right_exposure_jitter_ms", &timing.right_exposure_jitter_ms, 0, 100);
  // Jittered frames must stay in order.
  if (t.Has("frame_jitter_ms") && !(2e-3 * timing.frame_jitter_ms < 1.0 / timing.frame_rate_hz))
    t["frame_jitter_ms"].Fail("must be less than half the frame interval");
  return timing;
}

}  // namespace internal

namespace {

using internal::ReadTrajectory;

RigPerturbation ReadPerturbation(const Node& p, RigPerturbation r) {
  p.ExpectMap({"right_yaw_deg", "right_pitch_deg", "right_roll_deg", "right_focal_scale",
               "left_focal_scale"});
  p.Get("right_yaw_deg", &r.right_yaw_deg, -10, 10);
  p.Get("right_pitch_deg", &r.right_pitch_deg, -10, 10);
  p.Get("right_roll_deg", &r.right_roll_deg, -10, 10);
  p.Get("right_focal_scale", &r.right_focal_scale, 0.5, 2);
  p.Get("left_focal_scale", &r.left_focal_scale, 0.5, 2);
  return r;
}

void ReadOrigin(const Node& o, Scenario* s) {
  o.ExpectMap({"lat_deg", "lon_deg", "alt_m"});
  o.Get("lat_deg", &s->origin_lat_deg, -89, 89);
  o.Get("lon_deg", &s->origin_lon_deg, -180, 180);
  o.Get("alt_m", &s->origin_alt_m, -1000, 10000);
}

ImageSpec ReadImage(const Node& im, ImageSpec image) {
  im.ExpectMap({"supersample", "blur_sigma_px", "read_noise_dn", "exposure", "png_compression",
                "right_vertical_saddle"});
  im.Get("supersample", &image.supersample, 1, 4);
  im.Get("blur_sigma_px", &image.blur_sigma_px, 0, 10);
  im.Get("read_noise_dn", &image.read_noise_dn, 0, 50);
  im.Get("exposure", &image.exposure, 0, 10, true);
  im.Get("png_compression", &image.png_compression, 0, 9);
  im.Get("right_vertical_saddle", &image.right_vertical_saddle, -0.1, 0.1);
  return image;
}

// Default error models (docs/simulator-notes.md): GNSS 0.4/0.3/0.8 m Gauss-Markov, tau 60 s,
// 1 cm white; attitude 0.02/0.02/0.05 deg Gauss-Markov, tau 100 s, small white part. Targets
// carry the same GNSS receivers as the own ship.
void SetDefaultErrorModels(Scenario* s) {
  s->nav_position_error.gm_sigma = Eigen::Vector3d(0.4, 0.3, 0.8);
  s->nav_position_error.gm_tau_s = 60;
  s->nav_position_error.white = Eigen::Vector3d(0.01, 0.01, 0.02);
  s->nav_attitude_error.gm_sigma = Eigen::Vector3d(0.02, 0.02, 0.05);
  s->nav_attitude_error.gm_tau_s = 100;
  s->nav_attitude_error.white = Eigen::Vector3d(0.003, 0.003, 0.005);
  s->target_position_error = s->nav_position_error;
}

void ReadNavSystematics(const Node& e, double nav_rate_hz, NavSystematics* n) {
  e.Get("position_scale", &n->position_scale, -0.5, 0.5);
  if (e.Has("position_steps")) {
    const Node st = e["position_steps"];
    st.ExpectMap({"rate_hz", "sigma_m"});
    st.Get("rate_hz", &n->step_rate_hz, 0, 100);
    st.GetNonNegative("sigma_m", &n->step_sigma_m);
  }
  e.Get("heading_drift_deg_per_s", &n->heading_drift_deg_per_s, -10, 10);
  e.Get("attitude_increment_scale", &n->attitude_increment_scale, -0.5, 0.5);
  e.Get("timestamp_jitter_ms", &n->timestamp_jitter_ms, 0, 1000);
  // Jittered nav samples must stay in order (strictly increasing stamps).
  if (e.Has("timestamp_jitter_ms") && !(2e-3 * n->timestamp_jitter_ms < 1.0 / nav_rate_hz))
    e["timestamp_jitter_ms"].Fail("must be less than half the nav interval (timing.nav_rate_hz)");
}

void ReadErrorModels(const Node& root, Scenario* s) {
  if (root.Has("nav_error")) {
    const Node e = root["nav_error"];
    e.ExpectMap({"position_m", "attitude_deg", "position_scale", "position_steps",
                 "heading_drift_deg_per_s", "attitude_increment_scale", "timestamp_jitter_ms"});
    ReadNavSystematics(e, s->timing.nav_rate_hz, &s->nav_systematics);
    if (e.Has("position_m"))
      s->nav_position_error = ReadErrorModel(e["position_m"], s->nav_position_error);
    if (e.Has("attitude_deg"))
      s->nav_attitude_error = ReadErrorModel(e["attitude_deg"], s->nav_attitude_error);
  }
  if (root.Has("target_error")) {
    const Node e = root["target_error"];
    e.ExpectMap({"position_m"});
    if (e.Has("position_m"))
      s->target_position_error = ReadErrorModel(e["position_m"], s->target_position_error);
  }
}

SeaSpec ReadSea(const Node& n, SeaSpec sea) {
  n.ExpectMap(
      {"enabled", "albedo", "wave_contrast", "wave_length_m", "wave_speed_mps", "glint_rate"});
  n.Get("enabled", &sea.enabled);
  n.Get("albedo", &sea.albedo, 0, 1);
  n.Get("wave_contrast", &sea.wave_contrast, 0, 1);
  n.Get("wave_length_m", &sea.wave_length_m, 0, 1000, true);
  n.Get("wave_speed_mps", &sea.wave_speed_mps, 0, 100);
  n.Get("glint_rate", &sea.glint_rate, 0, 10);
  return sea;
}

SkySpec ReadSky(const Node& n, SkySpec sky) {
  n.ExpectMap({"horizon", "zenith", "cloud_contrast", "wind_mps", "cloud_height_m"});
  n.Get("horizon", &sky.horizon, 0, 1);
  n.Get("zenith", &sky.zenith, 0, 1);
  n.Get("cloud_contrast", &sky.cloud_contrast, 0, 1);
  n.Get("wind_mps", &sky.wind_mps);
  n.Get("cloud_height_m", &sky.cloud_height_m, 0, 1e5, true);
  return sky;
}

GroundSpec ReadGround(const Node& n, GroundSpec ground) {
  n.ExpectMap({"enabled", "down_m", "texel_m", "seed"});
  n.Get("enabled", &ground.enabled);
  n.Get("down_m", &ground.down_m, -1e4, 1e4);
  n.Get("texel_m", &ground.texel_m, 0.001, 10);
  n.Get("seed", &ground.seed, 0, kMaxSeed);
  return ground;
}

std::vector<TargetSpec> ReadTargets(const Node& ts) {
  std::vector<TargetSpec> targets;
  for (size_t i = 0; i < ts.SeqSize(); ++i) {
    const Node t = ts.At(i);
    t.ExpectMap({"name", "size_m", "antenna_m", "trajectory", "seed"});
    TargetSpec spec;
    spec.name = "target" + std::to_string(i);
    t.Get("name", &spec.name);
    t.GetPositive("size_m", &spec.size_m);
    t.Get("antenna_m", &spec.antenna_m);
    t.Get("seed", &spec.seed, 0, kMaxSeed);
    if (!t.Has("trajectory")) t.Fail("trajectory missing");
    spec.trajectory = ReadTrajectory(t["trajectory"]);
    targets.push_back(spec);
  }
  return targets;
}

OnshoreSpec ReadOnshore(const Node& o, OnshoreSpec on) {
  o.ExpectMap({"poses", "distance_m", "max_tilt_deg", "max_roll_deg", "margin_px", "board"});
  o.Get("poses", &on.poses, 1, 10000);
  if (o.Has("distance_m")) {
    const auto d = o["distance_m"].Vec2();
    if (!(d[0] > 0 && d[1] >= d[0])) o["distance_m"].Fail("need 0 < min <= max");
    on.min_distance_m = d[0];
    on.max_distance_m = d[1];
  }
  o.Get("max_tilt_deg", &on.max_tilt_deg, 0, 80);
  o.Get("max_roll_deg", &on.max_roll_deg, 0, 180);
  o.Get("margin_px", &on.margin_px, 0, 500);
  if (o.Has("board")) on.board = ReadBoard(o["board"]);
  return on;
}

void ReadTruth(const Node& n, Scenario* s) {
  n.ExpectMap({"depth_every", "right_depth"});
  n.Get("depth_every", &s->depth_every, 0, 100000);
  n.Get("right_depth", &s->write_right_depth);
}

// name, description, kind, the rig and how this session's rig differs from it.
void ReadIdentityAndRig(const Node& root, const std::string& path, Scenario* s) {
  s->path = path;
  s->name = std::filesystem::path(path).stem().string();
  root.Get("name", &s->name);
  root.Get("description", &s->description);
  root.Get("kind", &s->kind);
  if (s->kind != "sea" && s->kind != "onshore") root["kind"].Fail("must be sea or onshore");
  if (!root.Has("rig")) root.Fail("rig missing (e.g. rig: rig.yaml)");
  s->rig = internal::ReadRigReference(root["rig"], path);
  if (s->kind == "onshore") s->rig.body_from_cam0 = Rigid3::FromRollPitchYaw(M_PI / 2, 0, M_PI / 2);
  // Sea sessions: the rig has moved a little since the onshore calibration
  // (docs/simulator-notes.md).
  if (s->kind == "sea") {
    s->perturbation.right_yaw_deg = kSeaRightYawDeg;
    s->perturbation.right_focal_scale = kSeaRightFocalScale;
  }
  if (root.Has("rig_perturbation"))
    s->perturbation = ReadPerturbation(root["rig_perturbation"], s->perturbation);
}

// The world around the rig: sea, sky, ground, boxes, tag boards, target boats.
void ReadWorld(const Node& root, Scenario* s) {
  if (root.Has("sea")) s->sea = ReadSea(root["sea"], s->sea);
  if (s->kind == "onshore") s->sea.enabled = false;
  if (root.Has("sky")) s->sky = ReadSky(root["sky"], s->sky);
  if (root.Has("ground")) s->ground = ReadGround(root["ground"], s->ground);
  if (root.Has("boxes")) s->boxes = ReadBoxes(root["boxes"]);
  if (root.Has("tag_boards")) s->tag_boards = ReadTagBoards(root["tag_boards"]);
  if (root.Has("targets")) s->targets = ReadTargets(root["targets"]);
}

}  // namespace

Scenario LoadScenario(const std::string& path) {
  const Node root = LoadYamlFile(path);
  root.ExpectMap({"name", "description", "kind", "rig", "rig_perturbation", "origin", "timing",
                  "image", "ownship", "nav_error", "target_error", "sea", "sky", "ground", "boxes",
                  "tag_boards", "targets", "onshore", "truth"});
  Scenario s;
  ReadIdentityAndRig(root, path, &s);
  if (root.Has("origin")) ReadOrigin(root["origin"], &s);
  if (root.Has("timing")) s.timing = internal::ReadTiming(root["timing"], s.timing);
  if (root.Has("image")) s.image = ReadImage(root["image"], s.image);
  SetDefaultErrorModels(&s);
  ReadErrorModels(root, &s);
  if (root.Has("ownship")) {
    s.ownship = ReadTrajectory(root["ownship"]);
  } else {
    s.ownship.waypoints.push_back(Waypoint{0, Eigen::Vector3d::Zero(), 0.0});
  }
  ReadWorld(root, &s);
  if (root.Has("onshore")) s.onshore = ReadOnshore(root["onshore"], s.onshore);
  // An onshore session has one stereo pair per board pose.
  if (root.Has("onshore") || s.kind == "onshore") s.timing.frames = s.onshore.poses;
  if (root.Has("truth")) ReadTruth(root["truth"], &s);
  return s;
}

void ApplyRealisticErrors(Scenario* s) {
  if (s->kind == "onshore")
    throw InputError(s->path +
                     ": --realistic-errors: an onshore scenario has no navigation and a static "
                     "rig; it applies to sea scenarios");
  // Each value is a drive 0005 figure of docs/real-data.md; docs/scenario-format.md "Real-data
  // errors" gives the table row each one comes from.
  NavSystematics& n = s->nav_systematics;
  n.position_scale = -0.013;
  n.step_rate_hz = 1.0 / 16;
  n.step_sigma_m = Eigen::Vector3d(1.4, 1.4, 0);
  n.heading_drift_deg_per_s = 0.023;
  n.attitude_increment_scale = 0;
  n.timestamp_jitter_ms = std::min(5.0, 0.49e3 / s->timing.nav_rate_hz);
  s->timing.nav_clock_offset_ms = -9;
  s->timing.right_stamp_jitter_ms = 3.8;
  s->timing.right_exposure_jitter_ms = 0;
  s->timing.frame_jitter_ms = std::min(5.0, 0.49e3 / s->timing.frame_rate_hz);
  s->image.right_vertical_saddle = 0.009;
  s->name += "+realistic-errors";
}

std::string FindPreset(const std::string& name, const std::string& exe_path) {
  if (name.empty() || name.find('/') != std::string::npos)
    throw InputError("--preset: '" + name +
                     "' is not a preset name (use --scenario FILE for files)");
  std::string searched;
  for (const auto& d : PresetDirs(exe_path)) {
    std::string p = d + "/" + name + ".yaml";
    if (std::filesystem::is_regular_file(p)) return p;
    searched += "\n  " + p;
  }
  throw InputError("--preset: no preset '" + name + "'; searched:" + searched);
}

}  // namespace stereocal::sim
