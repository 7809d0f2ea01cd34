// Integration tests of compare / eval / report through the CLI: projection difference against
// python3-mrcal's mrcal.projection_diff, eval on a synthetic session, bad input.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/calibration_io.h"
#include "tests/eval/synthetic_session.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;

namespace {

nlohmann::json ParseLastJson(const std::string& out) {
  const size_t b = out.find('{');
  REQUIRE(b != std::string::npos);
  return nlohmann::json::parse(out.substr(b));
}

// Two realistic OPENCV8 camera pairs that differ as a refit would (focal, principal point,
// distortion), so the implied rotation matters.
Calibration ModelA() {
  Calibration c;
  c.rig.left = CameraModel(LensModel::kOpenCV8, {1238.2, 1237.1, 612.4, 538.9, -0.39, 0.22, 0.0003, -0.0002, -0.09, 0.01, 0.002, -0.01}, 1224, 1024);
  c.rig.right = CameraModel(LensModel::kOpenCV8, {1240.0, 1239.5, 620.1, 536.2, -0.40, 0.24, -0.0001, 0.0004, -0.11, 0.012, 0.001, -0.012}, 1224, 1024);
  c.rig.right_from_left = Rigid3(Eigen::AngleAxisd(-2.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(-1.8, 0.002, 0.03));
  return c;
}
Calibration ModelB() {
  Calibration c = ModelA();
  c.rig.left.intrinsics = {1241.9, 1240.2, 606.0, 543.5, -0.385, 0.205, 0.0006, -0.0005, -0.07, 0.008, 0.003, -0.02};
  c.rig.right.intrinsics = {1236.0, 1236.1, 625.0, 531.0, -0.41, 0.26, 0.0002, 0.0001, -0.12, 0.01, 0.001, -0.013};
  return c;
}

}  // namespace

TEST_CASE("compare: projection difference agrees with mrcal.projection_diff within 0.01 px", "[eval][compare][mrcal]") {
  test::TempDir tmp("compare");
  const Calibration a = ModelA(), b = ModelB();
  WriteCalDir(tmp / "a", a, false);
  WriteCalDir(tmp / "b", b, false);
  // The same pairs written separately with core's mrcal writer for python3-mrcal.
  WriteMrcalCameraModel(tmp / "a_left.cameramodel", a.rig.left, Rigid3(), false);
  WriteMrcalCameraModel(tmp / "b_left.cameramodel", b.rig.left, Rigid3(), false);
  WriteMrcalCameraModel(tmp / "a_right.cameramodel", a.rig.right, a.rig.right_from_left, false);
  WriteMrcalCameraModel(tmp / "b_right.cameramodel", b.rig.right, b.rig.right_from_left, false);
  const auto res = test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " + (tmp / "out") + " --json");
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  const nlohmann::json ours = ParseLastJson(res.output);
  for (const std::string side : {"left", "right"}) {
    const auto py = test::Run(std::string(STEREOCAL_PYTHON) + " " + test::SourcePath("tests/eval/mrcal_projdiff.py") + " " +
                              (tmp / ("a_" + side + ".cameramodel")) + " " + (tmp / ("b_" + side + ".cameramodel")) + " 60");
    INFO(py.output);
    REQUIRE(py.exit_code == 0);
    const nlohmann::json ref = ParseLastJson(py.output);
    INFO(side << ": ours " << ours[side].dump() << " mrcal " << ref.dump());
    WARN(side << " median |dq|: stereocal " << ours[side]["median_px"].get<double>() << " px, mrcal.projection_diff "
              << ref["median_px"].get<double>() << " px");
    CHECK(ref["median_px"].get<double>() > 0.5);  // the pair really differs
    CHECK(std::abs(ours[side]["median_px"].get<double>() - ref["median_px"].get<double>()) < 0.01);
    CHECK(std::abs(ours[side]["p95_px"].get<double>() - ref["p95_px"].get<double>()) < 0.05);
  }
  CHECK(ours["parameters"].size() == 12 + 12 + 6);
  CHECK(fs::exists(tmp / "out/projection_diff_left.png"));
  CHECK(fs::exists(tmp / "out/parameters.csv"));
  // Refuses to overwrite without --force.
  CHECK(test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " + (tmp / "out")).exit_code == 2);
}

TEST_CASE("compare: calibration of another image size is an input error", "[eval][compare][badinput]") {
  test::TempDir tmp("compare-size");
  Calibration a = ModelA(), b = ModelA();
  b.rig.left.width = b.rig.right.width = 2448;
  b.rig.left.height = b.rig.right.height = 2048;
  WriteCalDir(tmp / "a", a, false);
  WriteCalDir(tmp / "b", b, false);
  const auto res = test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " + (tmp / "out"));
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(res.output.find("image size") != std::string::npos);
}

TEST_CASE("eval on a synthetic session: truth rectifies, a perturbed calibration does not", "[eval][integration]") {
  test::TempDir tmp("eval");
  test::WriteSyntheticSession(tmp / "session");
  const StereoRig truth = test::SyntheticTruthRig();
  WriteCalDir(tmp / "perturbed", test::PerturbedCalibration(truth), false);
  const auto res = test::RunCli("eval --session " + (tmp / "session") + " --cal perturbed=" + (tmp / "perturbed") +
                                " --out " + (tmp / "eval") + " --num-disparities 64");
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  std::ifstream f(tmp / "eval/summary.json");
  const nlohmann::json s = nlohmann::json::parse(f);
  CHECK(s["schema"] == "stereocal-summary/1");
  REQUIRE(s["calibrations"].contains("truth"));
  REQUIRE(s["calibrations"].contains("perturbed"));
  const auto& t = s["calibrations"]["truth"];
  const auto& p = s["calibrations"]["perturbed"];
  // Truth against itself: zero projection difference; exact rectification.
  CHECK(t["projection_diff_to_truth"]["left"]["median_px"].get<double>() < 1e-6);
  CHECK(t["rectification"]["median_abs_dy_px"].get<double>() < 0.05);
  CHECK(t["rectification"]["true_median_abs_dy_px"].get<double>() < 1e-3);
  CHECK(t["rectification"]["matches"].get<int>() > 100);
  // Perturbed: relative yaw 0.05 deg and fx +0.3 % give a vertical disparity pattern (yaw couples
  // into dy away from the centre) and a disparity bias ~ f * 0.05 deg = 0.26 px.
  CHECK(p["projection_diff_to_truth"]["right"]["median_px"].get<double>() > 0.1);
  CHECK(p["projection_diff_to_truth"]["left"]["median_px"].get<double>() < 1e-6);
  CHECK(t["disparity"]["bad2_pct"].get<double>() < p["disparity"]["bad2_pct"].get<double>() + 1.0);
  CHECK(t["disparity"]["avgerr_px"].get<double>() < p["disparity"]["avgerr_px"].get<double>());
  // Depth: session has nav but no target; the section says so.
  CHECK(t["depth_vs_gnss"]["frames"] == 0);
  CHECK(t["depth_vs_gnss"]["note"].get<std::string>().find("target") != std::string::npos);
  for (const char* key : {"bad1_pct", "bad2_pct", "bad3_pct", "avgerr_px", "rms_px", "density_pct", "d1_pct"})
    CHECK(t["disparity"].contains(key));
  for (const char* file : {"rect_dy_truth.csv", "disparity_truth.pfm", "projdiff_perturbed_right.csv", "parameters.json"})
    CHECK(fs::exists(tmp / ("eval/" + std::string(file))));

  // Report without summary.json: exit 2. With: a self-contained HTML.
  fs::create_directories(tmp / "empty");
  CHECK(test::RunCli("report --eval " + (tmp / "empty") + " --out " + (tmp / "r.html")).exit_code == 2);
  const auto rep = test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "report.html"));
  INFO(rep.output);
  REQUIRE(rep.exit_code == 0);
  std::ifstream h(tmp / "report.html");
  const std::string html((std::istreambuf_iterator<char>(h)), std::istreambuf_iterator<char>());
  CHECK(html.find("data:image/png;base64,") != std::string::npos);
  CHECK(html.find("src=\"http") == std::string::npos);  // nothing external
  // Existing report is not overwritten without --force.
  CHECK(test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "report.html")).exit_code == 2);
}

TEST_CASE("eval bad input: other image size, missing frames, no calibration", "[eval][badinput]") {
  test::TempDir tmp("eval-bad");
  test::SyntheticOptions so;
  so.frames = 2;
  so.with_nav = false;
  test::WriteSyntheticSession(tmp / "session", so);
  Calibration big = test::PerturbedCalibration(test::SyntheticTruthRig(640, 480));
  WriteCalDir(tmp / "big", big, false);
  auto res = test::RunCli("eval --session " + (tmp / "session") + " --cal big=" + (tmp / "big") + " --out " + (tmp / "e1"));
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(res.output.find("image size") != std::string::npos);
  CHECK(test::RunCli("eval --session " + (tmp / "session") + " --cal nonsense --out " + (tmp / "e2")).exit_code == 2);
  CHECK(test::RunCli("eval --session " + (tmp / "nope") + " --out " + (tmp / "e3")).exit_code == 2);
  // An unreadable image (present but corrupt): the frame is skipped with a warning.
  const Session s = Session::Open(tmp / "session");
  { std::ofstream(s.frames(0).front().path, std::ios::trunc) << "not a png"; }
  res = test::RunCli("eval --session " + (tmp / "session") + " --out " + (tmp / "e4") + " --num-disparities 64");
  INFO(res.output);
  CHECK(res.exit_code == 0);
  CHECK(res.output.find("cannot read image") != std::string::npos);
  std::ifstream f(tmp / "e4/summary.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(j["frames_missing"] == 1);
  CHECK(j["calibrations"]["truth"]["frames_used"] == 1);
  CHECK(j["depth_available"] == false);
  CHECK(j["calibrations"]["truth"]["depth_vs_gnss"]["note"].get<std::string>().find("navigation") != std::string::npos);
}

TEST_CASE("demo refuses a non-empty output folder without --force", "[eval][demo][badinput]") {
  test::TempDir tmp("demo");
  { std::ofstream(tmp / "keep.txt") << "user data\n"; }
  const auto res = test::RunCli("demo --out " + tmp.path());
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(fs::exists(tmp / "keep.txt"));
}
