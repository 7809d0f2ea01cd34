// Unit tests of the simulator's pieces that need no rendering.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <numeric>

#include "core/error.h"
#include "sim/nav_noise.h"
#include "sim/scenario.h"
#include "sim/scene.h"
#include "sim/simulator.h"
#include "sim/texture.h"
#include "tests/sim/sim_test_scenes.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::sim;
using stereocal::sim::test_scenes::kInlineRig;

namespace {

std::string ErrorOf(const std::string& path) {
  try {
    LoadScenario(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("every preset loads and its target boat is in view most of the time") {
  for (const char* name : {"onshore", "s1-apriltags", "s2-facade", "traffic-approach",
                           "traffic-crossing", "traffic-overtaken", "joyride"}) {
    INFO(name);
    const Scenario s = LoadScenario(test::SourcePath(std::string("scenarios/") + name + ".yaml"));
    const StereoRig rig = s.TrueRig();
    CHECK(rig.left.width == 1224);
    CHECK(rig.left.height == 1024);
    CHECK(rig.Baseline() == Approx(1.8).epsilon(1e-9));
    if (s.kind == "onshore") {
      CHECK(s.timing.frames == 40);
      continue;
    }
    REQUIRE(!s.targets.empty());
    // Independent visibility check: project the boat's hull centre with core's camera model.
    int in_view = 0;
    double rmin = 1e9, rmax = 0;
    for (int i = 0; i < s.timing.frames; ++i) {
      const double t = s.FrameTime(i);
      const Rigid3 cam0_from_world = (s.ownship.NavFromBody(t) * s.rig.body_from_cam0).Inverse();
      const Eigen::Vector3d p =
          cam0_from_world * s.targets[0].trajectory.NavFromBody(t).translation;
      Eigen::Vector2d q;
      Eigen::Vector3d v;
      if (rig.left.Project(p, &q) && q.x() > 0 && q.y() > 0 && q.x() < 1223 && q.y() < 1023 &&
          rig.left.Unproject(q, &v) && (v.normalized() - p.normalized()).norm() < 1e-6) {
        ++in_view;
        rmin = std::min(rmin, p.norm());
        rmax = std::max(rmax, p.norm());
      }
    }
    CHECK(in_view > 0.75 * s.timing.frames);
    CHECK(rmin > 12);
    CHECK(rmax < 210);
  }
  // Thesis sizes.
  CHECK(LoadScenario(test::SourcePath("scenarios/s2-facade.yaml")).timing.frames == 147);
  CHECK(LoadScenario(test::SourcePath("scenarios/s1-apriltags.yaml")).timing.frames == 126);
}

TEST_CASE("sea presets perturb the shared rig: +0.05 deg relative yaw, +0.3 % right focal") {
  const Scenario on = LoadScenario(test::SourcePath("scenarios/onshore.yaml"));
  const Scenario sea = LoadScenario(test::SourcePath("scenarios/s2-facade.yaml"));
  const StereoRig a = on.TrueRig(), b = sea.TrueRig();
  CHECK(b.right.fx() / a.right.fx() == Approx(1.003).epsilon(1e-12));
  CHECK(b.left.fx() == a.left.fx());
  // Relative yaw: angle between the optical axes projected on the x-z plane of the left camera.
  auto yaw = [](const StereoRig& r) {
    const Eigen::Vector3d z = r.right_from_left.rotation.conjugate() * Eigen::Vector3d::UnitZ();
    return std::atan2(-z.x(), z.z()) * 180 / M_PI;
  };
  CHECK(yaw(a) == Approx(2.0).margin(0.01));
  CHECK(yaw(b) - yaw(a) == Approx(0.05).margin(1e-3));
  CHECK(b.Baseline() == Approx(1.8).epsilon(1e-12));
}

TEST_CASE("RightFromLeft: toe-in puts the right camera at +x, turned towards the left one") {
  const Rigid3 r = RightFromLeft(1.8, 2.0, 0, 0);
  const Eigen::Vector3d right_center_in_left = r.Inverse().translation;
  CHECK(right_center_in_left.norm() == Approx(1.8));
  CHECK(right_center_in_left.x() > 1.79);
  // The two optical axes converge in front of the rig: at z = B / tan(2 deg) / ... > 0.
  const Eigen::Vector3d right_axis = r.Inverse().rotation * Eigen::Vector3d::UnitZ();
  CHECK(right_axis.x() < 0);
  CHECK(std::acos(right_axis.z()) * 180 / M_PI == Approx(2.0).margin(1e-9));
}

TEST_CASE("invalid scenario files name the file and the key") {
  test::TempDir dir("sim-bad");
  const std::string base = std::string("kind: sea\n") + kInlineRig;
  const auto unknown = test::WriteFile(dir / "unknown.yaml", base + "imagez: {supersample: 2}\n");
  CHECK(ErrorOf(unknown).find("unknown.yaml") != std::string::npos);
  CHECK(ErrorOf(unknown).find("imagez") != std::string::npos);
  const auto nested = test::WriteFile(dir / "nested.yaml", base + "image: {supersampel: 2}\n");
  CHECK(ErrorOf(nested).find("image.supersampel") != std::string::npos);
  const auto type = test::WriteFile(dir / "type.yaml", base + "timing: {frames: lots}\n");
  CHECK(ErrorOf(type).find("timing.frames") != std::string::npos);
  const auto value = test::WriteFile(dir / "value.yaml", base + "image: {supersample: 0}\n");
  CHECK(ErrorOf(value).find("image.supersample") != std::string::npos);
  const auto neg = test::WriteFile(dir / "neg.yaml",
                                   base + "nav_error: {position_m: {gm_sigma: [0.4, -1, 0.8]}}\n");
  CHECK(ErrorOf(neg).find("nav_error.position_m.gm_sigma") != std::string::npos);
  const auto order = test::WriteFile(
      dir / "order.yaml",
      base + "ownship: {waypoints: [{t_s: 5, ned_m: [0, 0, 0]}, {t_s: 5, ned_m: [1, 0, 0]}]}\n");
  CHECK(ErrorOf(order).find("ownship.waypoints[1].t_s") != std::string::npos);
  const auto lens =
      test::WriteFile(dir / "lens.yaml",
                      "kind: sea\nrig: {lens_model: OPENCV5, left: {intrinsics: [1, 2]}, "
                      "right: {intrinsics: [1, 2]}}\n");
  CHECK(ErrorOf(lens).find("rig.left.intrinsics") != std::string::npos);
  const auto tex = test::WriteFile(
      dir / "tex.yaml",
      base + "boxes: [{center_ned_m: [1, 2, 3], size_m: [1, 1, 1], texture: marble}]\n");
  CHECK(ErrorOf(tex).find("boxes[0].texture") != std::string::npos);
  const auto rig = test::WriteFile(dir / "norig.yaml", "kind: sea\nrig: missing-rig.yaml\n");
  CHECK(ErrorOf(rig).find("missing-rig.yaml") != std::string::npos);
  const auto ok = test::WriteFile(dir / "ok.yaml", base);
  CHECK(ErrorOf(ok).empty());
}

TEST_CASE("Gauss-Markov error generator reproduces the configured statistics") {
  ErrorModel m;
  m.gm_sigma = Eigen::Vector3d(0.4, 0.3, 0.8);
  m.gm_tau_s = 60;
  m.white = Eigen::Vector3d(0.01, 0.01, 0.02);
  const double dt = 1.0;
  const int n = 400000;  // ~3300 correlation times: the std is known to about 1 %
  ErrorGenerator gen(m, 42);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d lag = Eigen::Vector3d::Zero(), prev_gm = Eigen::Vector3d::Zero();
  Eigen::Vector3d white2 = Eigen::Vector3d::Zero(), gm2 = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d gm;
    const Eigen::Vector3d e = gen.Next(dt, &gm);
    sum += e;
    sum2 += e.cwiseProduct(e);
    white2 += (e - gm).cwiseProduct(e - gm);
    gm2 += gm.cwiseProduct(gm);
    if (i > 0) lag += gm.cwiseProduct(prev_gm);
    prev_gm = gm;
  }
  for (int a = 0; a < 3; ++a) {
    const double mean = sum[a] / n;
    const double sd = std::sqrt(sum2[a] / n - mean * mean);
    const double expected = std::hypot(m.gm_sigma[a], m.white[a]);
    CHECK(std::abs(sd / expected - 1) < 0.15);
    CHECK(std::abs(sd / expected - 1) < 0.05);  // in fact much closer
    CHECK(std::sqrt(white2[a] / n) == Approx(m.white[a]).epsilon(0.05));
    // Lag-one autocorrelation of the Gauss-Markov part: exp(-dt/tau).
    const double rho = (lag[a] / (n - 1)) / (gm2[a] / n);
    CHECK(rho == Approx(std::exp(-dt / m.gm_tau_s)).margin(0.01));
  }
  // Same seed, same sequence; another seed, another one.
  ErrorGenerator g1(m, 7), g2(m, 7), g3(m, 8);
  for (int i = 0; i < 10; ++i) {
    const auto a = g1.Next(0.02), b = g2.Next(0.02), c = g3.Next(0.02);
    CHECK(a == b);
    CHECK(a != c);
  }
}

TEST_CASE("mip textures: bilinear at level 0, averages at coarse levels, wrap") {
  std::vector<float> t(16 * 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) t[y * 16 + x] = ((x + y) % 2) ? 1.f : 0.f;
  MipTexture tex(16, 16, t);
  CHECK(tex.Sample(0.5f, 0.5f, 0.5f) == Approx(0.0));
  CHECK(tex.Sample(1.5f, 0.5f, 0.5f) == Approx(1.0));
  CHECK(tex.Sample(1.0f, 0.5f, 0.5f) == Approx(0.5));               // halfway between texel centres
  CHECK(tex.Sample(16.5f, 0.5f, 0.5f) == Approx(0.0));              // wraps
  CHECK(tex.Sample(3.3f, 7.9f, 4.0f) == Approx(0.5).margin(1e-6));  // coarse level: the mean
  CHECK_THROWS(MipTexture(15, 16, std::vector<float>(15 * 16)));
}

TEST_CASE("onshore board poses cover the imager, 4-25 m, tilted up to 45 deg, inside both images") {
  const Scenario s = LoadScenario(test::SourcePath("scenarios/onshore.yaml"));
  const auto poses = GenerateBoardPoses(s, 1);
  REQUIRE(poses.size() == 40);
  const StereoRig rig = s.TrueRig();
  const BoardSpec& b = s.onshore.board;
  int cells[3][3] = {};
  double max_tilt = 0, dmin = 1e9, dmax = 0;
  for (const auto& p : poses) {
    const Eigen::Vector3d c =
        p * Eigen::Vector3d(0.5 * (b.cols - 2) * b.square_m, 0.5 * (b.rows - 2) * b.square_m, 0);
    dmin = std::min(dmin, c.norm());
    dmax = std::max(dmax, c.norm());
    const Eigen::Vector3d n = p.rotation * Eigen::Vector3d::UnitZ();
    max_tilt = std::max(max_tilt, std::acos(n.dot(c.normalized())) * 180 / M_PI);
    // All inner corners inside both images.
    for (int r = 0; r + 1 < b.rows; ++r)
      for (int k = 0; k + 1 < b.cols; ++k) {
        const Eigen::Vector3d x = p * Eigen::Vector3d(k * b.square_m, r * b.square_m, 0);
        Eigen::Vector2d ql, qr;
        REQUIRE(rig.left.Project(x, &ql));
        REQUIRE(rig.right.Project(rig.right_from_left * x, &qr));
        Eigen::Vector3d vl;
        REQUIRE(rig.left.Unproject(ql, &vl));
        CHECK((vl.normalized() - x.normalized()).norm() <
              1e-6);  // not folded back by the distortion
        CHECK((ql.x() > 0 && ql.y() > 0 && ql.x() < 1223 && ql.y() < 1023));
        CHECK((qr.x() > 0 && qr.y() > 0 && qr.x() < 1223 && qr.y() < 1023));
        cells[std::min(2, static_cast<int>(ql.y() / 1024 * 3))]
             [std::min(2, static_cast<int>(ql.x() / 1224 * 3))]++;
      }
  }
  for (auto& row : cells)
    for (int c : row) CHECK(c > 0);  // corners of the imager covered too
  // A 3.3 m board (with border) fits fully into both images from about 6 m on (at 4 m it is
  // wider than the right image once the 1.8 m baseline shifts it), so the nearest poses are ~6 m.
  CHECK(dmin < 8);
  CHECK(dmax > 18);
  CHECK(dmax < 26);
  CHECK(max_tilt > 30);
  CHECK(max_tilt < 47);
}
