// stereocal selfcal --method epipolar end to end on a short simulated session: a session without
// navigation runs (SRE refuses it), bad input exits 2, the incremental mode writes epochs.csv, and
// both methods go through one `stereocal eval`.
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "selfcal/rig_state.h"
#include "tests/selfcal/check_schema.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace stereocal;
using stereocal::selfcal::test::CheckCalibrationSchema;
using stereocal::test::RunCli;
using stereocal::test::TempDir;

namespace {

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

}  // namespace

TEST_CASE("selfcal --method epipolar: no navigation, bad input, incremental, eval with SRE",
          "[selfcal][epipolar][e2e]") {
  TempDir tmp("epipolar-e2e");
  const std::string s = tmp / "s";
  stereocal::test::SimulateSession(s, "s2-facade", 10);
  const std::string base = "selfcal --method epipolar --session " + s + " --init " + s + "/truth";

  // Bad input: exit 2 with the option or file named.
  auto r =
      RunCli("selfcal --method foo --session " + s + " --init " + s + "/truth --out " + tmp / "x");
  CHECK(r.exit_code == 2);
  r = RunCli(base + " --free left.fx --out " + tmp / "x");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("left.fx") != std::string::npos);
  // The right image's saddle is SRE's nuisance: to coplanarity alone it is a yaw.
  r = RunCli(base + " --free default,right.vertical_saddle --out " + tmp / "x");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("right.vertical_saddle") != std::string::npos);
  r = RunCli(base + " --max-pairs 1 --out " + tmp / "x");
  CHECK(r.exit_code == 2);
  r = RunCli("selfcal --method epipolar --session " + s + " --init " + tmp / "nope --out " +
             tmp / "x");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("nope") != std::string::npos);
  CHECK_FALSE(fs::exists(tmp / "x"));

  // A session without navigation (and without the camera mounting's use): valid for epipolar.
  const std::string nonav = tmp / "nonav";
  fs::copy(s, nonav, fs::copy_options::recursive);
  fs::remove_all(nonav + "/nav0");
  r = RunCli("selfcal --method epipolar --session " + nonav + " --init " + s + "/truth --out " +
             tmp / "epi");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json j = ReadJson(tmp / "epi/calibration.json");
  CHECK(j["method"] == "epipolar");
  CHECK(j["accepted"].is_boolean());
  CHECK(j["acceptance"]["held_out"]["matches"].get<int>() > 100);
  CHECK(j["state"]["free"].size() == 4);
  // Started at the truth: nothing to improve, so the do-no-harm test keeps the initial one.
  CHECK(j["accepted"] == false);
  CHECK(r.output.find("not accepted") != std::string::npos);
  CheckCalibrationSchema(tmp / "epi");
  // SRE needs the navigation and says so.
  r = RunCli("selfcal --session " + nonav + " --init " + s + "/truth --out " + tmp / "sre_nonav");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("navigation") != std::string::npos);
  // The output exists: no overwrite without --force.
  CHECK(RunCli(base + " --out " + tmp / "epi").exit_code == 2);

  // --no-acceptance: every pair solved on, the test off and named as the reason.
  r = RunCli(base + " --no-acceptance --out " + tmp / "noacc");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json na = ReadJson(tmp / "noacc/calibration.json");
  CHECK(na["accepted"] == false);
  CHECK(na["acceptance"].dump().find("--no-acceptance") != std::string::npos);
  CHECK(na["matches"]["held_out"] == 0);
  CHECK(na["matches"]["solve"] == na["matches"]["stereo"]);
  CheckCalibrationSchema(tmp / "noacc");

  // The right camera of --init turned by 0.3 deg about the vertical: the yaw moves back with no
  // check to decide it (no LiDAR; the navigation check measures the baseline), so it is held at
  // the initial calibration and the rest solved again (docs/epipolar.md).
  {
    Calibration turned = ReadCalDir(s + "/truth");
    const Eigen::Matrix3d ry =
        Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d::UnitY()).matrix();
    turned.rig.right_from_left = turned.rig.right_from_left * Rigid3(ry, Eigen::Vector3d::Zero());
    WriteCalDir(tmp / "turned", turned, false);
    r = RunCli("selfcal --method epipolar --session " + s + " --init " + tmp / "turned" +
               " --out " + tmp / "yawheld");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const nlohmann::json y = ReadJson(tmp / "yawheld/calibration.json");
    CHECK(y["acceptance"].dump().find("yaw held at the initial calibration") != std::string::npos);
    CHECK(y["state"]["free"].size() == 3);
    CHECK(y["state"]["free"].dump().find("yaw") == std::string::npos);
    auto yaw_deg = [](const Calibration& c) {
      return selfcal::RigState::FromRig(c.rig).rotation[selfcal::kYaw] * selfcal::kRadToDeg;
    };
    REQUIRE(std::abs(yaw_deg(turned) - yaw_deg(ReadCalDir(s + "/truth"))) > 0.2);  // a yaw turn
    CHECK(y["relative_deg"]["yaw"].get<double>() == Approx(yaw_deg(turned)).margin(1e-9));
    CheckCalibrationSchema(tmp / "yawheld");
  }

  // Incremental: one filtered estimate per solve epoch (pairs 4 and 9 are held out).
  r = RunCli(base + " --mode incremental --out " + tmp / "inc");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  {
    // The mode by name, and --detect-scale's default resolved to the method's (full size).
    std::ifstream f(tmp / "inc/calibration.json");
    const nlohmann::json options = nlohmann::json::parse(f)["options"];
    CHECK(options["mode"] == "incremental");
    CHECK(options["detect_scale"] == 1.0);
  }
  std::ifstream csv(tmp / "inc/epochs.csv");
  std::string line;
  int rows = 0;
  std::getline(csv, line);
  // docs/formats.md "epochs.csv": the fixed prefix, then the parameters, then their 1-sigma.
  CHECK(line.rfind("#epoch,pair,t_ns,observations,roll,pitch,yaw,right.focal_ratio", 0) == 0);
  CHECK(line.find(",sigma.roll") != std::string::npos);
  std::vector<int> pairs;
  while (std::getline(csv, line)) {
    const size_t a = line.find(','), b = line.find(',', a + 1);
    CHECK(std::stoi(line.substr(0, a)) == rows);
    pairs.push_back(std::stoi(line.substr(a + 1, b - a - 1)));
    ++rows;
  }
  CHECK(rows == 8);
  CHECK(pairs == std::vector<int>{0, 1, 2, 3, 5, 6, 7, 8});  // every 5th pair is held out
  CheckCalibrationSchema(tmp / "inc");

  // Both methods on the same session, in one eval.
  r = RunCli("selfcal --session " + s + " --init " + s + "/truth --out " + tmp / "sre" +
             " --temporal-gap 4");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CheckCalibrationSchema(tmp / "sre");
  r = RunCli("eval --session " + s + " --cal sre=" + tmp / "sre" +
             " --cal epipolar=" + tmp / "epi" + " --frames 2 --out " + tmp / "eval");
  INFO(r.output);
  // 3: a calibration missed eval's default thresholds (2 frames of a short session give thin
  // depth bins); summary.json is written either way, and its contents are what this checks.
  REQUIRE((r.exit_code == 0 || r.exit_code == 3));
  const nlohmann::json e = ReadJson(tmp / "eval/summary.json");
  CHECK(e["calibrations"].contains("sre"));
  CHECK(e["calibrations"].contains("epipolar"));
  CHECK(e["calibrations"].contains("truth"));
  CHECK(e["calibrations"]["epipolar"]["method"] == "epipolar");
  CHECK(e["calibrations"]["epipolar"]["accepted"] == false);  // eval shows the verdict
  // Which of the two came closer to the truth: at least the projection difference per camera,
  // and every entry names one of the two self-calibrations with both distances.
  REQUIRE(e["closer_to_truth"].size() >= 2);
  for (const auto& c : e["closer_to_truth"]) {
    CHECK((c["closer"] == "sre" || c["closer"] == "epipolar"));
    CHECK(c["distance_to_truth"].size() == 2);
    const double closer = c["distance_to_truth"][c["closer"].get<std::string>()];
    for (const auto& [name, d] : c["distance_to_truth"].items()) CHECK(closer <= d.get<double>());
  }
}

TEST_CASE("selfcal: an option of the other method exits 2 naming it, before any input is read",
          "[selfcal][epipolar]") {
  TempDir tmp("epipolar-options");
  const std::string base =
      "selfcal --session " + tmp / "none" + " --init " + tmp / "none" + " --out " + tmp / "x";
  for (const std::string sre_only :
       {"--constellations sre1", "--temporal-gap 4", "--no-whitening", "--per-cell 2",
        "--nav-prior white", "--nav-error position_tau_s=10", "--focal-prior independent",
        "--no-depth-split", "--depth-split-m 25"}) {
    const auto r = RunCli(base + " --method epipolar " + sre_only);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    const std::string name = sre_only.substr(0, sre_only.find(' '));
    CHECK(r.output.find(name + ": an option of --method sre only") != std::string::npos);
  }
  const auto r = RunCli(base + " --max-pairs 10");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--max-pairs: an option of --method epipolar only") != std::string::npos);
  CHECK_FALSE(fs::exists(tmp / "x"));
}
