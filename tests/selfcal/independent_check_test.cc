// Independent checks of the do-no-harm test (selfcal/independent_check.h): the verdict rule on
// hand-made errors, the held-out navigation scale check on synthetic triplets whose truth is
// known (tests/selfcal/synthetic.h), and the LiDAR depth check (apps/depth_checks.h) on a
// synthetic session whose truth depth serves as LiDAR (tests/eval/synthetic_session.h).
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>

#include "apps/depth_checks.h"
#include "selfcal/acceptance.h"
#include "selfcal/nav_scale_check.h"
#include "tests/eval/synthetic_session.h"
#include "tests/selfcal/synthetic.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::selfcal;

namespace {

CheckedError Measured(double error, double sigma) { return {true, "", error, sigma}; }

}  // namespace

TEST_CASE("independent checks: the verdict rule on hand-made errors", "[unit][acceptance]") {
  // A known scale error made worse: 0.1 % -> 1.2 % (+- 0.05 %): contradicted.
  const CheckResult worse =
      JudgeCheck("c", "m", "depth_scale", Measured(0.1, 0.05), Measured(1.2, 0.05));
  CHECK(worse.verdict == kContradicts);
  CHECK(worse.reason.find("sigma further") != std::string::npos);
  // A correct fix: 1.0 % -> 0.05 %: agrees.
  CHECK(JudgeCheck("c", "m", "depth_scale", Measured(1.0, 0.05), Measured(0.05, 0.05)).verdict ==
        kAgrees);
  // Within the 0.5 % tolerance and only 1 sigma further: agrees.
  CHECK(JudgeCheck("c", "m", "depth_scale", Measured(0.2, 0.1), Measured(-0.3, 0.1)).verdict ==
        kAgrees);
  // Outside the tolerance, further than the initial by 2 sigma: contradicted.
  const CheckResult outside =
      JudgeCheck("c", "m", "depth_scale", Measured(0.6, 0.05), Measured(-0.7, 0.05));
  CHECK(outside.verdict == kContradicts);
  CHECK(outside.reason.find("outside the tolerance") != std::string::npos);
  // Outside the tolerance but no further than the initial: agrees (no harm done).
  CHECK(JudgeCheck("c", "m", "depth_scale", Measured(0.9, 0.05), Measured(0.85, 0.05)).verdict ==
        kAgrees);
  // A yaw error of 0.5 deg made by the change (+- 0.002 deg): contradicted.
  const CheckResult yaw = JudgeCheck("c", "m", "yaw", Measured(0.0, 0.002), Measured(0.5, 0.002));
  CHECK(yaw.verdict == kContradicts);
  CHECK(yaw.unit == "deg");
  CHECK(yaw.tolerance == 0.01);
  // Too uncertain to tell 0.5 %: cannot decide, whatever the values.
  CHECK(JudgeCheck("c", "m", "depth_scale", Measured(0, 1.0), Measured(3.0, 1.0)).verdict ==
        kCannotDecide);
  // ... unless the change is many sigmas beyond the initial error: 7 sigma further contradicts.
  CHECK(JudgeCheck("c", "m", "depth_scale", Measured(0, 1.0), Measured(10.0, 1.0)).verdict ==
        kContradicts);
  CHECK(JudgeCheck("c", "m", "yaw", {false, "no bins", 0, 0}, Measured(0, 0.001)).verdict ==
        kNotMeasured);
  CHECK_THROWS_AS(JudgeCheck("c", "m", "yaw", Measured(0, 0), Measured(0, 0.001)), InputError);
}

TEST_CASE("independent checks: a contradiction vetoes, an undecided quantity is reported",
          "[unit][acceptance]") {
  Acceptance a;
  a.accepted = true;
  a.AddChecks({JudgeCheck("lidar", "m", "depth_scale", Measured(0.6, 0.05), Measured(-1.0, 0.05)),
               JudgeCheck("lidar", "m", "yaw", Measured(0.0, 0.002), Measured(0.001, 0.002))});
  CHECK_FALSE(a.accepted);
  REQUIRE(a.reasons.size() == 1);
  CHECK(a.reasons[0].find("lidar contradicts") != std::string::npos);
  CHECK(a.untested.empty());
  a.Recommend("INIT");
  CHECK(a.recommendation == "the initial calibration (INIT)");
  Acceptance b;
  b.AddChecks({JudgeCheck("nav", "m", "depth_scale", Measured(0, 1.0), Measured(0.5, 1.0))});
  CHECK(b.accepted);  // a check that cannot decide does not veto
  CHECK(b.untested == std::vector<std::string>{"depth_scale", "yaw"});
  REQUIRE(b.notes.size() == 2);
  CHECK(b.notes[0].find("did not test") != std::string::npos);
  CHECK(b.ToJson()["checks"][0]["verdict"] == "cannot decide");
}

TEST_CASE("independent checks: an unverifiable move needs a check that decided it",
          "[unit][acceptance]") {
  const std::string why = "seen only through a mimicked pattern";
  // No check decided the yaw: a 0.46 deg move is refused, a 0.005 deg one (within the 0.01 deg
  // tolerance) and no move are not.
  Acceptance a;
  a.AddChecks({});
  REQUIRE(a.accepted);
  a.RequireCheckedMove("yaw", 0.005, 0.01, "deg", why);
  a.RequireCheckedMove("yaw", -0.0, 0.01, "deg", why);
  CHECK(a.accepted);
  a.RequireCheckedMove("yaw", 0.46, 0.01, "deg", why);
  CHECK_FALSE(a.accepted);
  REQUIRE(a.reasons.size() == 1);
  CHECK(a.reasons[0].find("yaw moved 0.4600 deg") != std::string::npos);
  CHECK(a.reasons[0].find(why) != std::string::npos);
  // A check that decided the yaw (agrees: the move is what LiDAR says) lets the same move through.
  Acceptance b;
  b.AddChecks({JudgeCheck("lidar", "m", "yaw", Measured(0.46, 0.003), Measured(0.001, 0.003))});
  REQUIRE(b.accepted);
  b.RequireCheckedMove("yaw", 0.46, 0.01, "deg", why);
  CHECK(b.accepted);
  // A check too uncertain to decide does not vouch for it.
  Acceptance c;
  c.AddChecks({JudgeCheck("lidar", "m", "yaw", Measured(0.46, 0.3), Measured(0.0, 0.3))});
  c.RequireCheckedMove("yaw", 0.46, 0.01, "deg", why);
  CHECK_FALSE(c.accepted);
}

TEST_CASE("held-out navigation check: a known baseline or navigation scale error shows",
          "[unit][acceptance]") {
  const StereoRig truth = selfcal::test::TrueRig();
  selfcal::test::SyntheticOptions so;
  so.epochs = 16;
  so.per_epoch = 40;
  so.pixel_noise = 0.2;
  auto check = [&](double nav_scale) {
    so.nav_scale = nav_scale;
    const selfcal::test::Synthetic syn = selfcal::test::MakeSynthetic(truth, so);
    std::vector<int> frame;
    for (const Triplet& t : syn.data.triplets) frame.push_back(t.epoch);
    return NavScaleCheck(syn.data, frame, 0.1);
  };
  const NavScaleCheck right = check(1.0);
  const CheckedError at_truth = right.Measure(truth).baseline_scale;
  REQUIRE(at_truth.measured);
  CHECK_FALSE(right.Measure(truth).depth_scale.measured);  // not a check of f * B
  CHECK(std::abs(at_truth.error) < 2 * at_truth.sigma);
  CHECK(at_truth.sigma < 0.2);
  // The baseline 2 % long: the navigation says B_nav / B = 1 / 1.02.
  const StereoRig long_baseline = stereocal::test::Miscalibrated(truth, 0.0, 1.02).rig;
  const CheckedError too_long = right.Measure(long_baseline).baseline_scale;
  CHECK(too_long.error == Approx(100 * (1 / 1.02 - 1)).margin(0.2));
  CHECK(JudgeCheck("nav", "m", "baseline_scale", at_truth, too_long).verdict == kContradicts);
  CHECK(JudgeCheck("nav", "m", "baseline_scale", too_long, at_truth).verdict == kAgrees);
  // A navigation 2 % long says the true baseline is 2 % short: the check is only as good as the
  // navigation's scale (hence its own sigma, SelfCalibrationOptions::nav_scale_sigma_pct).
  CHECK(check(1.02).Measure(truth).baseline_scale.error == Approx(2.0).margin(0.3));
  // Too few triplets: not measured, and it says why.
  const NavScaleCheck empty(SreData{}, {}, 0.1);
  CHECK_FALSE(empty.Measure(truth).baseline_scale.measured);
  CHECK(empty.Measure(truth).baseline_scale.note.find("held-out triplets") != std::string::npos);
}

TEST_CASE("LiDAR depth check: a known yaw or baseline error is contradicted, the truth is not",
          "[unit][acceptance]") {
  stereocal::test::TempDir dir("lidar-check");
  const std::string session = dir / "session";
  stereocal::test::WriteSyntheticSession(session, {6, false, 320, 240, std::nullopt});
  stereocal::test::AddLidarFromTruth(session, 4);
  const StereoRig truth = stereocal::test::SyntheticTruthRig();
  apps::LidarCheckOptions o;
  o.lidar.bin_edges_m.clear();  // the plane lies 3.5-9.5 m away
  for (double e = 3.0; e <= 10.0; e += 0.5) o.lidar.bin_edges_m.push_back(e);
  o.lidar.fit_min_m = 3.0;
  o.lidar.fit_max_m = 10.0;
  const IndependentChecks checks = apps::SessionDepthChecks(Session::Open(session), o);
  REQUIRE(checks.size() == 1);
  const IndependentCheck& lidar = *checks[0];
  CHECK(lidar.Name() == "lidar_depth");
  const CheckMeasurement t = lidar.Measure(truth);
  REQUIRE(t.depth_scale.measured);
  REQUIRE(t.yaw.measured);
  INFO("truth: scale " << t.depth_scale.error << " +- " << t.depth_scale.sigma << " %, yaw "
                       << t.yaw.error << " +- " << t.yaw.sigma << " deg");
  CHECK(std::abs(t.depth_scale.error) < 0.3);
  CHECK(std::abs(t.yaw.error) < 0.05);
  const StereoRig yaw = stereocal::test::Miscalibrated(truth, 0.5, 1.0).rig;
  const StereoRig baseline = stereocal::test::Miscalibrated(truth, 0.0, 1.02).rig;
  const CheckMeasurement y = lidar.Measure(yaw), b = lidar.Measure(baseline);
  INFO("yaw rig: yaw " << y.yaw.error << " +- " << y.yaw.sigma << "; baseline rig: scale "
                       << b.depth_scale.error << " +- " << b.depth_scale.sigma);
  // The rig's yaw is short of the truth by 0.5 deg; its baseline 2 % long: depth 1 / 1.02.
  CHECK(y.yaw.error - t.yaw.error == Approx(-0.5).margin(0.1));
  CHECK(b.depth_scale.error - t.depth_scale.error == Approx(100 * (1 / 1.02 - 1)).margin(0.3));
  // The sigmas cover the truth's own error and are narrow enough to decide the change.
  CHECK(std::abs(t.depth_scale.error) < 3 * t.depth_scale.sigma);
  CHECK(std::abs(t.yaw.error) < 3 * t.yaw.sigma);
  CHECK(t.depth_scale.sigma < 0.5);
  // Six frames of one plane decide the yaw to about 0.02 deg (1-sigma), so the test's yaw
  // tolerance is 0.05 deg instead of the 0.01 deg a real drive's frames decide.
  CheckTolerances tol;
  tol.yaw_deg = 0.05;
  const std::vector<CheckResult> to_yaw = RunIndependentChecks(checks, truth, yaw, tol);
  const std::vector<CheckResult> to_baseline = RunIndependentChecks(checks, truth, baseline, tol);
  const std::vector<CheckResult> back = RunIndependentChecks(checks, baseline, truth, tol);
  REQUIRE(to_yaw.size() == 2);
  CHECK(to_yaw[1].quantity == "yaw");
  CHECK(to_yaw[1].verdict == kContradicts);
  CHECK(to_baseline[0].quantity == "depth_scale");
  CHECK(to_baseline[0].verdict == kContradicts);
  CHECK(back[0].verdict == kAgrees);
}

TEST_CASE("Target GNSS check: a known yaw or baseline error is measured against the boat's GNSS",
          "[unit][acceptance]") {
  // The session comes from the simulator's CLI, which `make unit` (the ASan run) does not build.
  if (!std::ifstream(STEREOCAL_CLI).good()) STEREOCAL_SKIP("the stereocal binary is not built");
  stereocal::test::TempDir dir("target-check");
  const std::string session = dir / "s";
  // The boat comes from 200 m towards the ferry: 16 pairs see it over 160-200 m.
  stereocal::test::SimulateSession(session, "traffic-approach", 16);
  const StereoRig truth = ReadCalDir(session + "/truth").rig;
  apps::LidarCheckOptions no_lidar;
  no_lidar.max_frames = 0;
  // Registered with the truth, as selfcal registers with its initial calibration.
  const IndependentChecks checks =
      apps::SessionDepthChecks(Session::Open(session), no_lidar, {}, truth);
  REQUIRE(checks.size() == 1);
  const IndependentCheck& gnss = *checks[0];
  CHECK(gnss.Name() == "target_gnss");
  const CheckMeasurement t = gnss.Measure(truth);
  INFO("truth: scale " << t.depth_scale.error << " +- " << t.depth_scale.sigma << " %, yaw "
                       << t.yaw.error << " +- " << t.yaw.sigma << " deg; " << t.yaw.note);
  REQUIRE(t.yaw.measured);
  // The truth's own error is the GNSS's and the stereo's: within 3 sigma of 0; 16 frames of one
  // boat decide the yaw to about 0.01 deg.
  CHECK(std::abs(t.depth_scale.error) < 3 * t.depth_scale.sigma);
  CHECK(std::abs(t.yaw.error) < 3 * t.yaw.sigma);
  CHECK(t.yaw.sigma < 0.02);
  const StereoRig yaw = stereocal::test::Miscalibrated(truth, 0.1, 1.0).rig;
  const StereoRig far_yaw = stereocal::test::Miscalibrated(truth, 0.3, 1.0).rig;
  const StereoRig baseline = stereocal::test::Miscalibrated(truth, 0.0, 1.03).rig;
  const CheckMeasurement y = gnss.Measure(yaw), b = gnss.Measure(baseline);
  INFO("yaw rig: yaw " << y.yaw.error << " +- " << y.yaw.sigma << "; baseline rig: scale "
                       << b.depth_scale.error << " +- " << b.depth_scale.sigma);
  REQUIRE(y.yaw.measured);
  REQUIRE(b.depth_scale.measured);
  // The rig's yaw short of the truth by 0.1 deg (registered where the truth found the hull,
  // though its depth is 14 % short at 180 m); its baseline 3 % long: depth 1 / 1.03, which over
  // one narrow band of ranges the check tells from a yaw only through its 1 % scale prior.
  CHECK(std::abs(y.yaw.error - t.yaw.error + 0.1) < 3 * y.yaw.sigma);
  CHECK(std::abs(b.depth_scale.error - t.depth_scale.error - 100 * (1 / 1.03 - 1)) <
        3 * b.depth_scale.sigma);
  const std::vector<CheckResult> to_yaw = RunIndependentChecks(checks, truth, far_yaw);
  const std::vector<CheckResult> back = RunIndependentChecks(checks, far_yaw, truth);
  REQUIRE(to_yaw.size() == 2);
  CHECK(to_yaw[1].quantity == "yaw");
  CHECK(to_yaw[1].verdict == kContradicts);
  CHECK(back[1].verdict != kContradicts);
  // With the LiDAR check off and no target track, no check.
  apps::TargetCheckOptions no_target;
  no_target.max_frames = 0;
  CHECK(apps::SessionDepthChecks(Session::Open(session), no_lidar, no_target, truth).empty());
  CHECK(apps::SessionDepthChecks(Session::Open(session), no_lidar).empty());  // no initial
}
