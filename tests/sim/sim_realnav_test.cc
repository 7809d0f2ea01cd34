// The simulator's real-data error keys (docs/scenario-format.md "nav_error", "timing", "image"),
// each against an independent computation: the truth trajectory's own speed, heading and rotation
// angles, hand-computed statistics of uniform and Poisson draws, and core's pinhole projection.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/error.h"
#include "core/navigation.h"
#include "core/yaml_reader.h"
#include "sim/nav_noise.h"
#include "sim/renderer.h"
#include "sim/scenario_internal.h"
#include "sim/simulator_internal.h"
#include "tests/sim/sim_test_scenes.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::sim;

namespace {

constexpr double kDeg = M_PI / 180.0;

// EmptySea without navigation errors: the ship lies still at the origin unless a test sails it.
Scenario QuietSea() {
  Scenario s = test_scenes::EmptySea();
  s.nav_position_error = ErrorModel();
  s.nav_attitude_error = ErrorModel();
  return s;
}

struct Stats {
  double mean = 0, sd = 0, min = INFINITY, max = -INFINITY;
};
Stats StatsOf(const std::vector<double>& v) {
  Stats st;
  double sum = 0, sum2 = 0;
  for (double x : v) {
    sum += x;
    sum2 += x * x;
    st.min = std::min(st.min, x);
    st.max = std::max(st.max, x);
  }
  st.mean = sum / v.size();
  st.sd = std::sqrt(sum2 / v.size() - st.mean * st.mean);
  return st;
}

// A uniform(-j, j) sample: within the bounds, mean 0 and sd j / sqrt(3), each to 4 standard errors.
void CheckUniform(const std::vector<double>& v, double j) {
  const Stats st = StatsOf(v);
  const double n = static_cast<double>(v.size());
  CHECK(st.min >= -j - 1e-12);
  CHECK(st.max <= j + 1e-12);
  CHECK(std::abs(st.mean) < 4 * j / std::sqrt(3 * n));
  // Var of x^2 for uniform(-j, j) is 4 j^4 / 45; the sd's standard error follows.
  CHECK(std::abs(st.sd - j / std::sqrt(3.0)) <
        4 * std::sqrt(4.0 / 45 / n) * j * j / (2 * j / std::sqrt(3.0)));
}

std::vector<Eigen::Vector3d> ReportedNed(const std::vector<NavSample>& nav, const LocalNed& ned) {
  std::vector<Eigen::Vector3d> p;
  for (const auto& n : nav) p.push_back(ned.FromGeodetic(n.lat_deg, n.lon_deg, n.alt_m));
  return p;
}

}  // namespace

TEST_CASE("nav position_scale: the reported speed over ground is the truth's times (1 + scale)") {
  Scenario s = QuietSea();
  // 5 m/s: 300 m north and 400 m east in 100 s (hand-computed speed).
  s.ownship.waypoints = {Waypoint{0, Eigen::Vector3d::Zero(), std::nullopt},
                         Waypoint{100, Eigen::Vector3d(300, 400, 0), std::nullopt}};
  s.nav_systematics.position_scale = -0.013;
  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  const auto times = internal::SampleTimes(1, 99, 2);
  const auto p = ReportedNed(internal::ReportedNav(s, 3, ned, times), ned);
  for (size_t k = 1; k < p.size(); ++k)
    CHECK((p[k] - p[k - 1]).norm() / 0.5 == Approx(5.0 * (1 - 0.013)).epsilon(1e-6));
  // The first sample is where the truth is: the scale acts on the displacement from it.
  CHECK((p[0] - s.ownship.Position(1)).norm() < 1e-6);
}

TEST_CASE("nav position_steps: Poisson-timed jumps of the configured size that stay") {
  Scenario s = QuietSea();
  s.nav_systematics.step_rate_hz = 0.1;
  s.nav_systematics.step_sigma_m = Eigen::Vector3d(2, 1, 0);
  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  const double dt = 1, span = 20000;
  const auto p =
      ReportedNed(internal::ReportedNav(s, 5, ned, internal::SampleTimes(0, span, 1 / dt)), ned);
  std::vector<double> north, east;
  double max_down = 0;
  for (size_t k = 1; k < p.size(); ++k) {
    const Eigen::Vector3d d = p[k] - p[k - 1];
    max_down = std::max(max_down, std::abs(d.z()));
    if (d.head<2>().norm() < 1e-6) continue;  // no step in this interval
    north.push_back(d.x());
    east.push_back(d.y());
  }
  // An interval holds at least one step with probability 1 - exp(-rate dt).
  const double expected = span * (1 - std::exp(-0.1 * dt));
  CHECK(std::abs(north.size() - expected) < 4 * std::sqrt(expected));
  // Intervals with two or more steps (a fraction ~rate dt / 2 of them) widen the jumps slightly.
  const double widen = std::sqrt(0.1 * dt / (1 - std::exp(-0.1 * dt)));
  CHECK(StatsOf(north).sd == Approx(2 * widen).epsilon(0.05));
  CHECK(StatsOf(east).sd == Approx(1 * widen).epsilon(0.05));
  CHECK(max_down < 1e-6);
}

TEST_CASE("nav heading drift and attitude increment scale against the true attitude") {
  Scenario s = QuietSea();
  // A turn from north to east with seaway roll and pitch: rotations about several axes.
  s.ownship.waypoints = {Waypoint{0, Eigen::Vector3d::Zero(), 0.0},
                         Waypoint{60, Eigen::Vector3d(100, 100, 0), 90.0}};
  s.ownship.roll_amp_deg = 3;
  s.ownship.pitch_amp_deg = 1;
  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  const auto times = internal::SampleTimes(0, 60, 5);
  auto true_q = [&](double t) { return s.ownship.NavFromBody(t).rotation; };
  auto reported_q = [](const NavSample& n) {
    return Rigid3::FromRollPitchYaw(n.roll, n.pitch, n.yaw).rotation;
  };

  s.nav_systematics.heading_drift_deg_per_s = 0.023;
  auto nav = internal::ReportedNav(s, 1, ned, times);
  for (size_t k = 0; k < times.size(); ++k) {
    const Eigen::Vector3d rpy = s.ownship.NavFromBody(times[k]).RollPitchYaw();
    CHECK(std::remainder(nav[k].yaw - rpy[2], 2 * M_PI) ==
          Approx(0.023 * kDeg * times[k]).margin(1e-9));
    CHECK(nav[k].roll == Approx(rpy[0]).margin(1e-9));
    CHECK(nav[k].pitch == Approx(rpy[1]).margin(1e-9));
  }

  s.nav_systematics.heading_drift_deg_per_s = 0;
  s.nav_systematics.attitude_increment_scale = 0.01;
  nav = internal::ReportedNav(s, 1, ned, times);
  const Eigen::Quaterniond q0 = true_q(0);
  for (size_t k = 1; k < times.size(); ++k) {
    const Eigen::AngleAxisd truth(q0.conjugate() * true_q(times[k]));
    const Eigen::AngleAxisd reported(reported_q(nav[0]).conjugate() * reported_q(nav[k]));
    CHECK(reported.angle() == Approx(1.01 * truth.angle()).epsilon(1e-7));
    CHECK(reported.axis().dot(truth.axis()) == Approx(1).margin(1e-9));
  }
}

TEST_CASE("nav timestamp jitter: uniform within +-j, stamps in order; zero keys change nothing") {
  Scenario s = QuietSea();
  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  const auto times = internal::SampleTimes(0, 1000, 50);
  const auto clean = internal::ReportedNav(s, 9, ned, times);
  s.nav_systematics.timestamp_jitter_ms = 5;
  s.timing.nav_clock_offset_ms = -9;
  const auto nav = internal::ReportedNav(s, 9, ned, times);
  std::vector<double> err_s;
  for (size_t k = 0; k < nav.size(); ++k) {
    err_s.push_back(1e-9 * static_cast<double>(nav[k].t_ns - clean[k].t_ns) + 9e-3);
    if (k > 0) CHECK(nav[k].t_ns > nav[k - 1].t_ns);
    CHECK(nav[k].lat_deg == clean[k].lat_deg);  // only the stamps move
  }
  CheckUniform(err_s, 5e-3);

  // Every systematic key 0: the true pose comes back bit for bit.
  const Rigid3 pose = Rigid3::FromRollPitchYaw(0.1, -0.2, 2.9, Eigen::Vector3d(3, -4, 0.5));
  NavSystematicError none(NavSystematics(), 1, 2, Rigid3(), 0);
  const Rigid3 back = none.Apply(12.5, pose);
  CHECK(back.translation == pose.translation);
  CHECK(back.rotation.coeffs() == pose.rotation.coeffs());
  CHECK(none.NextStampJitterS() == 0);
}

TEST_CASE("timing jitters: frame times, right stamps and right exposures, per frame, uniform") {
  Scenario s = QuietSea();
  s.timing.frames = 4000;
  s.timing.frame_rate_hz = 10;
  s.timing.frame_jitter_ms = 5;
  s.timing.right_stamp_jitter_ms = 3.8;
  s.timing.right_exposure_jitter_ms = 1;
  internal::DrawTimingJitter(&s, 4);
  std::vector<double> frame_err;
  for (int i = 0; i < s.timing.frames; ++i) frame_err.push_back(s.FrameTime(i) - i / 10.0);
  CheckUniform(frame_err, 5e-3);
  CheckUniform(s.timing_draws.right_stamp_s, 3.8e-3);
  CheckUniform(s.timing_draws.right_exposure_s, 1e-3);
  // Independent streams: the stamp and exposure draws are uncorrelated.
  double cov = 0;
  for (int i = 0; i < s.timing.frames; ++i)
    cov += s.timing_draws.right_stamp_s[i] * s.timing_draws.right_exposure_s[i];
  const double corr = cov / s.timing.frames / (3.8e-3 / std::sqrt(3.0)) / (1e-3 / std::sqrt(3.0));
  CHECK(std::abs(corr) < 4 / std::sqrt(s.timing.frames));
  // A shorter session draws the same first frames (--frames does not change them).
  Scenario shorter = s;
  shorter.timing.frames = 10;
  internal::DrawTimingJitter(&shorter, 4);
  for (int i = 0; i < 10; ++i) CHECK(shorter.FrameTime(i) == s.FrameTime(i));
  // Pairing must accept the jittered right stamps.
  REQUIRE(internal::MakeSessionInfo(s, 4).pair_tolerance_ms.has_value());
  CHECK(*internal::MakeSessionInfo(s, 4).pair_tolerance_ms >= 3.8 + 1);
  CHECK_FALSE(internal::MakeSessionInfo(QuietSea(), 4).pair_tolerance_ms.has_value());
}

TEST_CASE("right_vertical_saddle: pixel (u, v) shows what the model puts at (u, v - c fy x y)") {
  const CameraModel cam(LensModel::kPinhole, {150, 140, 100, 50}, 200, 100);
  const double c = 0.02;
  const CameraRays plain(cam, 1, 1), warped(cam, 1, 1, c);
  for (int v : {0, 20, 50, 99})
    for (int u : {0, 37, 100, 199}) {
      const float* r = warped.CenterRay(u, v);
      Eigen::Vector2d q;
      REQUIRE(cam.Project(Eigen::Vector3d(r[0], r[1], r[2]), &q));
      const double x = (u - 100) / 150.0, y = (v - 50) / 140.0;
      CHECK(q.x() == Approx(u).margin(1e-4));
      CHECK(q.y() == Approx(v - c * 140 * x * y).margin(1e-4));
      const float* p = plain.CenterRay(u, v);
      REQUIRE(cam.Project(Eigen::Vector3d(p[0], p[1], p[2]), &q));
      CHECK(q.y() == Approx(v).margin(1e-4));
    }
}

TEST_CASE("real-data keys: read from the file, range-checked; --realistic-errors on sea only") {
  test::TempDir dir("sim-realnav");
  const std::string rig =
      "rig: {lens_model: PINHOLE, left: {intrinsics: [60, 60, 32, 24]}, right: {intrinsics: [60, "
      "60, 32, 24]}, width: 64, height: 48}\n";
  const auto good = test::WriteFile(
      dir / "good.yaml",
      "kind: sea\n" + rig +
          "timing: {frame_rate_hz: 10, frame_jitter_ms: 4, right_stamp_jitter_ms: 3, "
          "right_exposure_jitter_ms: 0.5}\n"
          "image: {right_vertical_saddle: 0.009}\n"
          "nav_error: {position_scale: -0.01, position_steps: {rate_hz: 0.05, sigma_m: [1, 2, 0]}, "
          "heading_drift_deg_per_s: 0.02, attitude_increment_scale: 0.003, timestamp_jitter_ms: "
          "5}\n");
  const Scenario s = LoadScenario(good);
  CHECK(s.timing.frame_jitter_ms == 4);
  CHECK(s.timing.right_stamp_jitter_ms == 3);
  CHECK(s.timing.right_exposure_jitter_ms == 0.5);
  CHECK(s.image.right_vertical_saddle == 0.009);
  CHECK(s.nav_systematics.position_scale == -0.01);
  CHECK(s.nav_systematics.step_rate_hz == 0.05);
  CHECK(s.nav_systematics.step_sigma_m == Eigen::Vector3d(1, 2, 0));
  CHECK(s.nav_systematics.heading_drift_deg_per_s == 0.02);
  CHECK(s.nav_systematics.attitude_increment_scale == 0.003);
  CHECK(s.nav_systematics.timestamp_jitter_ms == 5);

  const auto frame =
      test::WriteFile(dir / "frame.yaml",
                      "kind: sea\n" + rig + "timing: {frame_rate_hz: 10, frame_jitter_ms: 50}\n");
  test::ExpectInputError([&] { LoadScenario(frame); },
                         {"frame.yaml", "timing.frame_jitter_ms", "half the frame interval"});
  const auto nav = test::WriteFile(dir / "nav.yaml",
                                   "kind: sea\n" + rig + "nav_error: {timestamp_jitter_ms: 10}\n");
  test::ExpectInputError([&] { LoadScenario(nav); }, {"nav.yaml", "nav_error.timestamp_jitter_ms"});

  Scenario real = s;
  ApplyRealisticErrors(&real);
  CHECK(real.nav_systematics.position_scale == -0.013);
  CHECK(real.nav_systematics.heading_drift_deg_per_s == 0.023);
  CHECK(real.timing.right_stamp_jitter_ms == 3.8);
  CHECK(real.image.right_vertical_saddle == 0.009);
  Scenario onshore = s;
  onshore.kind = "onshore";
  test::ExpectInputError([&] { ApplyRealisticErrors(&onshore); }, {"onshore", "sea scenarios"});
}
