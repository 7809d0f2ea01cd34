// End to end: a short simulated s2-facade session through `stereocal selfcal`, compared with the
// simulator's truth (independent of selfcal: truth/*.cameramodel); the independent LiDAR check
// with the truth depth as LiDAR.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "selfcal/rig_state.h"
#include "tests/eval/synthetic_session.h"
#include "tests/selfcal/check_schema.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::selfcal::test::CheckCalibrationSchema;
using stereocal::test::RunCli;
using stereocal::test::TempDir;

namespace {

// Started at the truth, a run must not walk away from it: relative yaw (and pitch, when asked)
// within 0.02 deg, the left fx within 0.5 % (the drift figures are in docs/selfcal.md). Returns
// the run's calibration.
Calibration CheckStaysAtTruth(const std::string& caldir, const std::string& truth_dir,
                              bool check_pitch) {
  const Calibration est = ReadCalDir(caldir);
  const selfcal::RigState e = selfcal::RigState::FromRig(est.rig),
                          t = selfcal::RigState::FromRig(ReadCalDir(truth_dir).rig);
  CHECK(std::abs(e.rotation[selfcal::kYaw] - t.rotation[selfcal::kYaw]) * selfcal::kRadToDeg <
        0.02);
  if (check_pitch)
    CHECK(std::abs(e.rotation[selfcal::kPitch] - t.rotation[selfcal::kPitch]) * selfcal::kRadToDeg <
          0.02);
  CHECK(std::abs(e.left[0] / t.left[0] - 1) < 0.005);
  return est;
}

}  // namespace

TEST_CASE("selfcal on a short simulated s2-facade session stays at the true rig",
          "[selfcal][e2e]") {
  TempDir tmp("selfcal-e2e");
  stereocal::test::SimulateSession(tmp / "s", "s2-facade", 12);
  // Init = truth: a run must not walk away from it (the drift figures are in docs/selfcal.md).
  const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "s/truth" +
                        " --out " + tmp / "out" + " --temporal-gap 4");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Calibration est = CheckStaysAtTruth(tmp / "out", tmp / "s/truth", true);
  CHECK(est.info["method"] == "sre");
  CHECK(est.info["triplets"]["sre1"]["used"].get<int>() > 50);
  CHECK(est.info["triplets"]["sre2"]["used"].get<int>() > 50);
  CHECK(est.info["observability"]["weakest"].size() > 0);
  CheckCalibrationSchema(tmp / "out");
  // The nuisances are estimated (the saddle by default) but named as absent from the models.
  CHECK(est.info["state"]["not_in_camera_models"] ==
        nlohmann::json({"nav_dt", "right_dt", "right.vertical_saddle"}));
  const auto free = est.info["state"]["free"].get<std::vector<std::string>>();
  CHECK(std::find(free.begin(), free.end(), "right.vertical_saddle") != free.end());
  // Output exists: a second run without --force is refused.
  CHECK(RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "s/truth" + " --out " +
               tmp / "out")
            .exit_code == 2);
}

namespace {

std::vector<double> StateValues(const std::string& caldir) {
  std::ifstream f(caldir + "/calibration.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  return j["state"]["values"].get<std::vector<double>>();
}

}  // namespace

TEST_CASE("selfcal on a short forward-moving session runs end to end and is deterministic",
          "[selfcal][e2e]") {
  TempDir tmp("selfcal-forward");
  // The forward-motion preset with a turn (scenarios/harbour-turn.yaml), its first 14 pairs.
  stereocal::test::SimulateSession(tmp / "s", "harbour-turn", 14);
  const std::string base =
      "selfcal --session " + tmp / "s" + " --init " + tmp / "s/truth" + " --temporal-gap 3";
  const auto a = RunCli(base + " --threads 1 --out " + tmp / "a");
  INFO(a.output);
  REQUIRE(a.exit_code == 0);
  const auto b = RunCli(base + " --threads 2 --out " + tmp / "b");
  INFO(b.output);
  REQUIRE(b.exit_code == 0);
  // Same session and options, other thread count: the same calibration (triplet order, FLANN
  // trees and keypoint order do not follow the thread timing).
  const std::vector<double> va = StateValues(tmp / "a"), vb = StateValues(tmp / "b");
  REQUIRE(va.size() == vb.size());
  for (size_t i = 0; i < va.size(); ++i)
    CHECK(std::abs(va[i] - vb[i]) <= 1e-9 * std::max(1.0, std::abs(va[i])));
  // Started at the truth, a short forward run must not walk away from it.
  const Calibration est = CheckStaysAtTruth(tmp / "a", tmp / "s/truth", false);
  // The enumerated options by name, and --detect-scale's default resolved to SRE's (hand-written:
  // docs/selfcal.md, README).
  const nlohmann::json& options = est.info["options"];
  CHECK(options["nav_prior"] == "gauss-markov");
  CHECK(options["mode"] == "batch");
  CHECK(options["features"] == "sift");
  CHECK(options["focal_prior"] == "structured");
  CHECK(options["detect_scale"] == 0.75);
  CheckCalibrationSchema(tmp / "a");
  CheckCalibrationSchema(tmp / "b");
}

TEST_CASE(
    "selfcal on a session whose only structure is far away is not accepted and keeps the "
    "initial calibration",
    "[selfcal][e2e]") {
  TempDir tmp("selfcal-far");
  // joyride: open water, the shoreline 650-900 m away and one boat; 10 pairs. At that range the
  // scale restraints carry no information (every triplet fails the parallax gate), which is an
  // answer, not a failure: exit 0, "not accepted" with the reason, the initial rig in the CALDIR.
  stereocal::test::SimulateSession(tmp / "s", "joyride", 10);
  const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "s/truth" +
                        " --out " + tmp / "out");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("not accepted") != std::string::npos);
  const Calibration est = ReadCalDir(tmp / "out");
  const Calibration init = ReadCalDir(tmp / "s/truth");
  CHECK(est.info["accepted"] == false);
  const std::string reason = est.info["acceptance"]["reasons"][0];
  CHECK(reason.find("cannot support") != std::string::npos);
  CHECK(reason.find("parallax") != std::string::npos);
  CHECK(est.info["acceptance"]["recommendation"].get<std::string>().find(tmp / "s/truth") !=
        std::string::npos);
  for (int i = 0; i < 4; ++i) {
    CHECK(est.rig.left.intrinsics[i] == init.rig.left.intrinsics[i]);
    CHECK(est.rig.right.intrinsics[i] == init.rig.right.intrinsics[i]);
  }
  CHECK((est.rig.right_from_left.translation - init.rig.right_from_left.translation).norm() == 0);
  // Nothing was estimated, so the uncertainty is the prior's, not a claim of certainty.
  const auto& names = est.info["state"]["names"];
  const auto& sigma = est.info["state"]["sigma"];
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == "yaw" || names[i] == "left.fx") CHECK(sigma[i].get<double>() > 0);
  CheckCalibrationSchema(tmp / "out");
}

namespace {

// The truth's CALDIR with the right camera's focal lengths times `right` and all four times
// `common` (the prior's values; its calibration.json stays the truth's, so the sigmas do too).
void WriteFocalScaled(const std::string& truth_dir, const std::string& out, double right,
                      double common) {
  Calibration c = ReadCalDir(truth_dir);
  for (int i = 0; i < 2; ++i) {
    c.rig.right.intrinsics[i] *= right * common;
    c.rig.left.intrinsics[i] *= common;
  }
  WriteCalDir(out, c, false);
}

const nlohmann::json* FindCheck(const nlohmann::json& acceptance, const std::string& name,
                                const std::string& quantity) {
  for (const nlohmann::json& c : acceptance["checks"])
    if (c["name"] == name && c["quantity"] == quantity) return &c;
  return nullptr;
}

// A selfcal run that must succeed: its CALDIR, its output and its LiDAR depth-scale verdict.
struct LidarCheckedRun {
  Calibration cal;
  std::string output, depth_scale_verdict;
};
LidarCheckedRun RunWithLidarCheck(const std::string& command, const std::string& out) {
  const auto r = RunCli(command + " --out " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  LidarCheckedRun run{ReadCalDir(out), r.output, ""};
  const nlohmann::json& acceptance = run.cal.info["acceptance"];
  INFO(acceptance.dump(1));
  const nlohmann::json* scale = FindCheck(acceptance, "lidar_depth", "depth_scale");
  REQUIRE(scale);
  run.depth_scale_verdict = (*scale)["verdict"].get<std::string>();
  return run;
}

}  // namespace

TEST_CASE(
    "selfcal's independent LiDAR check: a fixed focal is accepted, a solve forced wrong is not",
    "[selfcal][e2e]") {
  TempDir tmp("selfcal-checks");
  stereocal::test::SimulateSession(tmp / "s", "s2-facade", 12);
  // The simulator's truth depth, sampled sparsely, is the session's LiDAR (independent of selfcal).
  stereocal::test::AddLidarFromTruth(tmp / "s", 4);
  // The target boat is 20 m away, the quay 38 m, the facades 40-80 m: the LiDAR fit over 15-80 m.
  const std::string base = "selfcal --session " + tmp / "s" +
                           " --temporal-gap 4 --lidar-check-range-m 15 80 --lidar-check-frames 12";
  // (a) The right camera's focal lengths 0.1 % long in the initial calibration (0.5 px of vertical
  // disparity at the image's edges; more would leave SGBM too few points to measure the initial
  // calibration): fixed, accepted, and the LiDAR check does not contradict it.
  WriteFocalScaled(tmp / "s/truth", tmp / "init", 1.001, 1.0);
  const LidarCheckedRun a = RunWithLidarCheck(base + " --init " + tmp / "init", tmp / "a");
  CHECK(a.depth_scale_verdict != "contradicts");
  CHECK(a.cal.info["accepted"] == true);
  CheckCalibrationSchema(tmp / "a");
  // (b) The same start, but a prior whose four focal lengths are 2 % short: where the data do
  // not decide the common scale the solve goes to the prior, so depth gets 2 % shorter. The LiDAR
  // check contradicts it and the run is not accepted (the move limit refuses it too).
  WriteFocalScaled(tmp / "s/truth", tmp / "prior", 1.0, 0.98);
  const LidarCheckedRun b =
      RunWithLidarCheck(base + " --init " + tmp / "init" + " --prior " + tmp / "prior", tmp / "b");
  CHECK(b.depth_scale_verdict == "contradicts");
  CHECK(b.cal.info["accepted"] == false);
  bool reason = false;
  for (const auto& r : b.cal.info["acceptance"]["reasons"])
    reason = reason || r.get<std::string>().find("lidar_depth contradicts") != std::string::npos;
  CHECK(reason);
  CHECK(b.output.find("lidar_depth contradicts") != std::string::npos);
  CheckCalibrationSchema(tmp / "b");
}
