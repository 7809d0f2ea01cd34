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

namespace stereocal::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;

using Node = ::stereocal::YamlNode;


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
  const auto v = n["intrinsics"].Doubles(NumIntrinsics(lens));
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
  const std::set<std::string> textures = {"facade", "concrete", "container", "hull", "asphalt", "foliage"};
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
    b.Get("seed", &s.seed, 0, 1 << 30);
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
    b.Get("first_id", &s.first_id, 0, 586);
    if (s.first_id + s.cols * s.rows > 587) b.Fail("tag ids exceed tag36h11's 587 codes");
    boards.push_back(s);
  }
  return boards;
}

BoardSpec ReadBoard(const Node& n) {
  n.ExpectMap({"type", "squares", "tags", "square_m", "tag_size_m", "tag_spacing", "border_m", "first_id"});
  BoardSpec b;
  n.Get("type", &b.type);
  if (b.type != "chessboard" && b.type != "apriltag-grid")
    n["type"].Fail("must be chessboard or apriltag-grid");
  const char* count_key = b.type == "chessboard" ? "squares" : "tags";
  if (b.type == "apriltag-grid") {
    b.cols = 6;
    b.rows = 3;
    b.square_m = 0.4;
  }
  if (n.Has(count_key)) {
    const auto c = n[count_key].Doubles(2);
    if (c[0] < 1 || c[1] < 1 || c[0] != std::floor(c[0]) || c[1] != std::floor(c[1]) || c[0] > 200 || c[1] > 200)
      n[count_key].Fail("expected two positive integers");
    b.cols = static_cast<int>(c[0]);
    b.rows = static_cast<int>(c[1]);
  }
  if (b.type == "chessboard" && (b.cols < 3 || b.rows < 3)) n[count_key].Fail("need at least 3 x 3 squares");
  n.Get(b.type == "chessboard" ? "square_m" : "tag_size_m", &b.square_m, 0, 10, true);
  n.Get("tag_spacing", &b.tag_spacing, 0, 10);
  n.Get("border_m", &b.border_m, 0, 10);
  n.Get("first_id", &b.first_id, 0, 586);
  if (b.type == "apriltag-grid" && b.first_id + b.cols * b.rows > 587) n.Fail("tag ids exceed tag36h11's 587 codes");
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
  const Eigen::Matrix3d bar_from_left_R = Eigen::AngleAxisd(half, Eigen::Vector3d::UnitY()).toRotationMatrix();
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
  if (i + 1 < w.size()) d = w[i + 1].ned_m - w[i].ned_m;
  else if (i > 0) d = w[i].ned_m - w[i - 1].ned_m;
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

Scenario LoadScenario(const std::string& path) {
  const Node root = LoadYamlFile(path);
  root.ExpectMap({"name", "description", "kind", "rig", "rig_perturbation", "origin", "timing",
                  "image", "ownship", "nav_error", "target_error", "sea", "sky", "ground", "boxes",
                  "tag_boards", "targets", "onshore", "truth"});
  Scenario s;
  s.path = path;
  s.name = std::filesystem::path(path).stem().string();
  root.Get("name", &s.name);
  root.Get("description", &s.description);
  root.Get("kind", &s.kind);
  if (s.kind != "sea" && s.kind != "onshore") root["kind"].Fail("must be sea or onshore");

  // Rig: a file name (relative to this scenario file) or an inline map.
  if (!root.Has("rig")) root.Fail("rig missing (e.g. rig: rig.yaml)");
  if (root["rig"].raw().IsScalar()) {
    std::filesystem::path rp = root["rig"].String();
    if (rp.is_relative()) rp = std::filesystem::path(path).parent_path() / rp;
    const Node rn = LoadYamlFile(rp.string());
    rn.ExpectMap({"rig"});
    if (!rn.Has("rig")) rn.Fail("rig missing");
    s.rig = ReadRig(rn["rig"]);
  } else {
    s.rig = ReadRig(root["rig"]);
  }
  if (s.kind == "onshore") s.rig.body_from_cam0 = Rigid3::FromRollPitchYaw(M_PI / 2, 0, M_PI / 2);

  // Sea sessions: the rig has moved a little since the onshore calibration (docs/simulator-notes.md).
  if (s.kind == "sea") {
    s.perturbation.right_yaw_deg = 0.05;
    s.perturbation.right_focal_scale = 1.003;
  }
  if (root.Has("rig_perturbation")) {
    const Node p = root["rig_perturbation"];
    p.ExpectMap({"right_yaw_deg", "right_pitch_deg", "right_roll_deg", "right_focal_scale", "left_focal_scale"});
    p.Get("right_yaw_deg", &s.perturbation.right_yaw_deg, -10, 10);
    p.Get("right_pitch_deg", &s.perturbation.right_pitch_deg, -10, 10);
    p.Get("right_roll_deg", &s.perturbation.right_roll_deg, -10, 10);
    p.Get("right_focal_scale", &s.perturbation.right_focal_scale, 0.5, 2);
    p.Get("left_focal_scale", &s.perturbation.left_focal_scale, 0.5, 2);
  }
  if (root.Has("origin")) {
    const Node o = root["origin"];
    o.ExpectMap({"lat_deg", "lon_deg", "alt_m"});
    o.Get("lat_deg", &s.origin_lat_deg, -89, 89);
    o.Get("lon_deg", &s.origin_lon_deg, -180, 180);
    o.Get("alt_m", &s.origin_alt_m, -1000, 10000);
  }
  if (root.Has("timing")) {
    const Node t = root["timing"];
    t.ExpectMap({"start_unix_s", "frame_rate_hz", "frames", "nav_rate_hz", "nav_clock_offset_ms",
                 "right_delay_ms", "margin_s", "target_rate_hz"});
    if (t.Has("start_unix_s")) {
      const long long v = t["start_unix_s"].Int();
      if (v < 0 || v > 4'000'000'000LL) t["start_unix_s"].Fail("out of range [0, 4e9]");
      s.timing.start_ns = v * 1'000'000'000LL;
    }
    t.Get("frame_rate_hz", &s.timing.frame_rate_hz, 0, 1000, true);
    t.Get("frames", &s.timing.frames, 1, 100000);
    t.Get("nav_rate_hz", &s.timing.nav_rate_hz, 0, 1000, true);
    t.Get("target_rate_hz", &s.timing.target_rate_hz, 0, 1000, true);
    t.Get("nav_clock_offset_ms", &s.timing.nav_clock_offset_ms, -1000, 1000);
    t.Get("right_delay_ms", &s.timing.right_delay_ms, -100, 100);
    t.Get("margin_s", &s.timing.margin_s, 0, 3600);
  }
  if (root.Has("image")) {
    const Node im = root["image"];
    im.ExpectMap({"supersample", "blur_sigma_px", "read_noise_dn", "exposure", "png_compression"});
    im.Get("supersample", &s.image.supersample, 1, 4);
    im.Get("blur_sigma_px", &s.image.blur_sigma_px, 0, 10);
    im.Get("read_noise_dn", &s.image.read_noise_dn, 0, 50);
    im.Get("exposure", &s.image.exposure, 0, 10, true);
    im.Get("png_compression", &s.image.png_compression, 0, 9);
  }
  // Default error models (docs/simulator-notes.md): GNSS 0.4/0.3/0.8 m Gauss-Markov, tau 60 s, 1 cm white;
  // attitude 0.02/0.02/0.05 deg Gauss-Markov, tau 100 s, small white part.
  s.nav_position_error.gm_sigma = Eigen::Vector3d(0.4, 0.3, 0.8);
  s.nav_position_error.gm_tau_s = 60;
  s.nav_position_error.white = Eigen::Vector3d(0.01, 0.01, 0.02);
  s.nav_attitude_error.gm_sigma = Eigen::Vector3d(0.02, 0.02, 0.05);
  s.nav_attitude_error.gm_tau_s = 100;
  s.nav_attitude_error.white = Eigen::Vector3d(0.003, 0.003, 0.005);
  s.target_position_error = s.nav_position_error;
  if (root.Has("nav_error")) {
    const Node e = root["nav_error"];
    e.ExpectMap({"position_m", "attitude_deg"});
    if (e.Has("position_m")) s.nav_position_error = ReadErrorModel(e["position_m"], s.nav_position_error);
    if (e.Has("attitude_deg")) s.nav_attitude_error = ReadErrorModel(e["attitude_deg"], s.nav_attitude_error);
  }
  if (root.Has("target_error")) {
    const Node e = root["target_error"];
    e.ExpectMap({"position_m"});
    if (e.Has("position_m")) s.target_position_error = ReadErrorModel(e["position_m"], s.target_position_error);
  }
  if (root.Has("ownship")) {
    s.ownship = ReadTrajectory(root["ownship"]);
  } else {
    s.ownship.waypoints.push_back(Waypoint{0, Eigen::Vector3d::Zero(), 0.0});
  }
  if (root.Has("sea")) {
    const Node n = root["sea"];
    n.ExpectMap({"enabled", "albedo", "wave_contrast", "wave_length_m", "wave_speed_mps", "glint_rate"});
    n.Get("enabled", &s.sea.enabled);
    n.Get("albedo", &s.sea.albedo, 0, 1);
    n.Get("wave_contrast", &s.sea.wave_contrast, 0, 1);
    n.Get("wave_length_m", &s.sea.wave_length_m, 0, 1000, true);
    n.Get("wave_speed_mps", &s.sea.wave_speed_mps, 0, 100);
    n.Get("glint_rate", &s.sea.glint_rate, 0, 10);
  }
  if (s.kind == "onshore") s.sea.enabled = false;
  if (root.Has("sky")) {
    const Node n = root["sky"];
    n.ExpectMap({"horizon", "zenith", "cloud_contrast", "wind_mps", "cloud_height_m"});
    n.Get("horizon", &s.sky.horizon, 0, 1);
    n.Get("zenith", &s.sky.zenith, 0, 1);
    n.Get("cloud_contrast", &s.sky.cloud_contrast, 0, 1);
    n.Get("wind_mps", &s.sky.wind_mps);
    n.Get("cloud_height_m", &s.sky.cloud_height_m, 0, 1e5, true);
  }
  if (root.Has("ground")) {
    const Node n = root["ground"];
    n.ExpectMap({"enabled", "down_m", "texel_m", "seed"});
    n.Get("enabled", &s.ground.enabled);
    n.Get("down_m", &s.ground.down_m, -1e4, 1e4);
    n.Get("texel_m", &s.ground.texel_m, 0.001, 10);
    n.Get("seed", &s.ground.seed, 0, 1 << 30);
  }
  if (root.Has("boxes")) s.boxes = ReadBoxes(root["boxes"]);
  if (root.Has("tag_boards")) s.tag_boards = ReadTagBoards(root["tag_boards"]);
  if (root.Has("targets")) {
    const Node ts = root["targets"];
    for (size_t i = 0; i < ts.SeqSize(); ++i) {
      const Node t = ts.At(i);
      t.ExpectMap({"name", "size_m", "antenna_m", "trajectory", "seed"});
      TargetSpec spec;
      spec.name = "target" + std::to_string(i);
      t.Get("name", &spec.name);
      t.GetPositive("size_m", &spec.size_m);
      t.Get("antenna_m", &spec.antenna_m);
      t.Get("seed", &spec.seed, 0, 1 << 30);
      if (!t.Has("trajectory")) t.Fail("trajectory missing");
      spec.trajectory = ReadTrajectory(t["trajectory"]);
      s.targets.push_back(spec);
    }
  }
  if (root.Has("onshore")) {
    const Node o = root["onshore"];
    o.ExpectMap({"poses", "distance_m", "max_tilt_deg", "max_roll_deg", "margin_px", "board"});
    o.Get("poses", &s.onshore.poses, 1, 10000);
    if (o.Has("distance_m")) {
      const auto d = o["distance_m"].Vec2();
      if (!(d[0] > 0 && d[1] >= d[0])) o["distance_m"].Fail("need 0 < min <= max");
      s.onshore.min_distance_m = d[0];
      s.onshore.max_distance_m = d[1];
    }
    o.Get("max_tilt_deg", &s.onshore.max_tilt_deg, 0, 80);
    o.Get("max_roll_deg", &s.onshore.max_roll_deg, 0, 180);
    o.Get("margin_px", &s.onshore.margin_px, 0, 500);
    if (o.Has("board")) s.onshore.board = ReadBoard(o["board"]);
    s.timing.frames = s.onshore.poses;
  } else if (s.kind == "onshore") {
    s.timing.frames = s.onshore.poses;
  }
  if (root.Has("truth")) {
    const Node n = root["truth"];
    n.ExpectMap({"depth_every", "right_depth"});
    n.Get("depth_every", &s.depth_every, 0, 100000);
    n.Get("right_depth", &s.write_right_depth);
  }
  return s;
}

std::string FindPreset(const std::string& name, const std::string& exe_path) {
  if (name.empty() || name.find('/') != std::string::npos)
    throw InputError("--preset: '" + name + "' is not a preset name (use --scenario FILE for files)");
  std::string searched;
  for (const auto& d : PresetDirs(exe_path)) {
    const std::string p = d + "/" + name + ".yaml";
    if (std::filesystem::is_regular_file(p)) return p;
    searched += "\n  " + p;
  }
  throw InputError("--preset: no preset '" + name + "'; searched:" + searched);
}

}  // namespace stereocal::sim
