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

// summary.json matches docs/schemas/summary.schema.json (python3-jsonschema).
void RequireValidSummary(const std::string& path) {
  const auto v = test::ValidateJson("summary", path);
  INFO(v.output);
  REQUIRE(v.exit_code == 0);
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

nlohmann::json ParseLastJson(const std::string& out) {
  const size_t b = out.find('{');
  REQUIRE(b != std::string::npos);
  return nlohmann::json::parse(out.substr(b));
}

// Two realistic OPENCV8 camera pairs that differ as a refit would (focal, principal point,
// distortion), so the implied rotation matters.
Calibration ModelA() {
  Calibration c;
  c.rig.left = CameraModel(
      LensModel::kOpenCV8,
      {1238.2, 1237.1, 612.4, 538.9, -0.39, 0.22, 0.0003, -0.0002, -0.09, 0.01, 0.002, -0.01}, 1224,
      1024);
  c.rig.right = CameraModel(
      LensModel::kOpenCV8,
      {1240.0, 1239.5, 620.1, 536.2, -0.40, 0.24, -0.0001, 0.0004, -0.11, 0.012, 0.001, -0.012},
      1224, 1024);
  c.rig.right_from_left =
      Rigid3(Eigen::AngleAxisd(-2.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix(),
             Eigen::Vector3d(-1.8, 0.002, 0.03));
  return c;
}
Calibration ModelB() {
  Calibration c = ModelA();
  c.rig.left.intrinsics = {1241.9, 1240.2,  606.0, 543.5, -0.385, 0.205,
                           0.0006, -0.0005, -0.07, 0.008, 0.003,  -0.02};
  c.rig.right.intrinsics = {1236.0, 1236.1, 625.0, 531.0, -0.41, 0.26,
                            0.0002, 0.0001, -0.12, 0.01,  0.001, -0.013};
  return c;
}

// eval of a one-frame synthetic session (no navigation) with the given --cal arguments, then
// report --eval; returns report.html's text (EVAL in tmp/eval).
std::string EvalOneFrameReport(const test::TempDir& tmp, const std::string& cal_args) {
  test::SyntheticOptions so;
  so.frames = 1;
  so.with_nav = false;
  test::WriteSyntheticSession(tmp / "session", so);
  auto res = test::RunCli("eval --session " + (tmp / "session") + " " + cal_args + " --out " +
                          (tmp / "eval") + " --num-disparities 64");
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  res = test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "report.html"));
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  return ReadText(tmp / "report.html");
}

}  // namespace

// mrcal.projection_diff (python3-mrcal) on the same pair written as .cameramodel files.
nlohmann::json MrcalProjectionDiff(const std::string& a, const std::string& b, bool whole) {
  const auto py = test::Run(std::string(STEREOCAL_PYTHON) + " " +
                            test::SourcePath("tests/eval/mrcal_projdiff.py") + " " + a + " " + b +
                            " 60" + (whole ? " whole" : ""));
  INFO(py.output);
  REQUIRE(py.exit_code == 0);
  return ParseLastJson(py.output);
}

TEST_CASE("compare: projection difference agrees with mrcal.projection_diff within 0.002 px",
          "[eval][compare][mrcal]") {
  test::TempDir tmp("compare");
  const Calibration a = ModelA(), b = ModelB();
  WriteCalDir(tmp / "a", a, false);
  WriteCalDir(tmp / "b", b, false);
  // The same pairs written separately with core's mrcal writer for python3-mrcal.
  WriteMrcalCameraModel(tmp / "a_left.cameramodel", a.rig.left, Rigid3(), false);
  WriteMrcalCameraModel(tmp / "b_left.cameramodel", b.rig.left, Rigid3(), false);
  WriteMrcalCameraModel(tmp / "a_right.cameramodel", a.rig.right, a.rig.right_from_left, false);
  WriteMrcalCameraModel(tmp / "b_right.cameramodel", b.rig.right, b.rig.right_from_left, false);
  // Default: mrcal's focus radius without uncertainties, min(W, H) / 6; --focus-radius 0: the
  // whole imager.
  for (const bool whole : {false, true}) {
    const std::string out = tmp / (whole ? "out_whole" : "out");
    const auto res = test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " +
                                  out + " --json" + (whole ? " --focus-radius 0" : ""));
    INFO(res.output);
    REQUIRE(res.exit_code == 0);
    const nlohmann::json ours = ParseLastJson(res.output);
    for (const std::string side : {"left", "right"}) {
      const nlohmann::json ref = MrcalProjectionDiff(tmp / ("a_" + side + ".cameramodel"),
                                                     tmp / ("b_" + side + ".cameramodel"), whole);
      INFO(side << (whole ? " whole imager" : " default radius") << ": ours " << ours[side].dump()
                << " mrcal " << ref.dump());
      if (whole) {
        CHECK(ours[side]["focus_radius_px"].is_null());
      } else {
        CHECK(ours[side]["focus_radius_px"].get<double>() == Approx(1024.0 / 6));
      }
      CHECK(ref["median_px"].get<double>() > 0.5);  // the pair really differs
      for (const char* figure : {"median_px", "mean_px", "p95_px", "max_px"})
        CHECK(std::abs(ours[side][figure].get<double>() - ref[figure].get<double>()) < 0.002);
    }
    CHECK(ours["parameters"].size() == 12 + 12 + 6);
  }
  CHECK(fs::exists(tmp / "out/projection_diff_left.png"));
  CHECK(fs::exists(tmp / "out/parameters.csv"));
  // The text output names the radius; --radius is the option's earlier name.
  const auto text = test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " +
                                 (tmp / "out_text") + " --radius 300");
  INFO(text.output);
  CHECK(text.exit_code == 0);
  CHECK(text.output.find("focus radius 300") != std::string::npos);
  const nlohmann::json written =
      nlohmann::json::parse(std::ifstream(tmp / "out_text/compare.json"));
  CHECK(written["left"]["focus_radius_px"] == 300.0);
  // Refuses to overwrite without --force.
  CHECK(
      test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " + (tmp / "out"))
          .exit_code == 2);
}

TEST_CASE("compare: calibration of another image size is an input error",
          "[eval][compare][badinput]") {
  test::TempDir tmp("compare-size");
  Calibration a = ModelA(), b = ModelA();
  b.rig.left.width = b.rig.right.width = 2448;
  b.rig.left.height = b.rig.right.height = 2048;
  WriteCalDir(tmp / "a", a, false);
  WriteCalDir(tmp / "b", b, false);
  const auto res = test::RunCli("compare --a " + (tmp / "a") + " --b " + (tmp / "b") + " --out " +
                                (tmp / "out"));
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(res.output.find("image size") != std::string::npos);
}

TEST_CASE("eval on a synthetic session: truth rectifies, a perturbed calibration does not",
          "[eval][integration]") {
  test::TempDir tmp("eval");
  test::WriteSyntheticSession(tmp / "session");
  const StereoRig truth = test::SyntheticTruthRig();
  WriteCalDir(tmp / "perturbed", test::PerturbedCalibration(truth), false);
  const auto res = test::RunCli("eval --session " + (tmp / "session") +
                                " --cal perturbed=" + (tmp / "perturbed") + " --out " +
                                (tmp / "eval") + " --num-disparities 64");
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  RequireValidSummary(tmp / "eval/summary.json");
  std::ifstream f(tmp / "eval/summary.json");
  const nlohmann::json s = nlohmann::json::parse(f);
  CHECK(s["format"] == "stereocal-summary/1");
  // Every output is renamed into place: no temporary file is left.
  for (const auto& e : fs::directory_iterator(tmp / "eval"))
    CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  REQUIRE(s["calibrations"].contains("truth"));
  REQUIRE(s["calibrations"].contains("perturbed"));
  const auto& t = s["calibrations"]["truth"];
  const auto& p = s["calibrations"]["perturbed"];
  // Truth against itself: zero projection difference; exact rectification.
  CHECK(t["projection_diff_to_truth"]["left"]["median_px"].get<double>() < 1e-6);
  // mrcal's default focus radius, min(W, H) / 6 of the 320 x 240 imager.
  CHECK(t["projection_diff_to_truth"]["left"]["focus_radius_px"].get<double>() == Approx(40.0));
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
  for (const char* key :
       {"bad1_pct", "bad2_pct", "bad3_pct", "avgerr_px", "rms_px", "density_pct", "d1_pct"})
    CHECK(t["disparity"].contains(key));
  for (const char* file : {"rect_dy_truth.csv", "disparity_truth.pfm",
                           "projdiff_perturbed_right.csv", "parameters.json"})
    CHECK(fs::exists(tmp / ("eval/" + std::string(file))));

  // Report without summary.json: exit 2. With: a self-contained HTML.
  fs::create_directories(tmp / "empty");
  CHECK(test::RunCli("report --eval " + (tmp / "empty") + " --out " + (tmp / "r.html")).exit_code ==
        2);
  const auto rep =
      test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "report.html"));
  INFO(rep.output);
  REQUIRE(rep.exit_code == 0);
  const std::string html = ReadText(tmp / "report.html");
  CHECK(html.find("data:image/png;base64,") != std::string::npos);
  CHECK(html.find("src=\"http") == std::string::npos);  // nothing external
  CHECK(html.find("within 40.0 px of the imager centre") != std::string::npos);
  // Existing report is not overwritten without --force.
  CHECK(test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "report.html"))
            .exit_code == 2);
}

TEST_CASE("eval bad input: other image size, missing frames, no calibration", "[eval][badinput]") {
  test::TempDir tmp("eval-bad");
  test::SyntheticOptions so;
  so.frames = 2;
  so.with_nav = false;
  test::WriteSyntheticSession(tmp / "session", so);
  Calibration big = test::PerturbedCalibration(test::SyntheticTruthRig(640, 480));
  WriteCalDir(tmp / "big", big, false);
  auto res = test::RunCli("eval --session " + (tmp / "session") + " --cal big=" + (tmp / "big") +
                          " --out " + (tmp / "e1"));
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(res.output.find("image size") != std::string::npos);
  CHECK(
      test::RunCli("eval --session " + (tmp / "session") + " --cal nonsense --out " + (tmp / "e2"))
          .exit_code == 2);
  CHECK(test::RunCli("eval --session " + (tmp / "nope") + " --out " + (tmp / "e3")).exit_code == 2);
  // An unreadable image (present but corrupt): the frame is skipped with a warning.
  const Session s = Session::Open(tmp / "session");
  { std::ofstream(s.frames(0).front().path, std::ios::trunc) << "not a png"; }
  res = test::RunCli("eval --session " + (tmp / "session") + " --out " + (tmp / "e4") +
                     " --num-disparities 64");
  INFO(res.output);
  CHECK(res.exit_code == 0);
  CHECK(res.output.find("cannot read image") != std::string::npos);
  RequireValidSummary(tmp / "e4/summary.json");
  std::ifstream f(tmp / "e4/summary.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(j["frames_missing"] == 1);
  CHECK(j["calibrations"]["truth"]["frames_used"] == 1);
  CHECK(j["depth_available"] == false);
  CHECK(j["calibrations"]["truth"]["depth_vs_gnss"]["note"].get<std::string>().find("navigation") !=
        std::string::npos);
}

TEST_CASE("demo refuses a non-empty output folder without --force", "[eval][demo][badinput]") {
  test::TempDir tmp("demo");
  { std::ofstream(tmp / "keep.txt") << "user data\n"; }
  const auto res = test::RunCli("demo --out " + tmp.path());
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(fs::exists(tmp / "keep.txt"));
}

TEST_CASE("eval: the calibrations' own timings_s reach summary.json and the report",
          "[eval][integration]") {
  test::TempDir tmp("eval-timings");
  Calibration cal = test::PerturbedCalibration(test::SyntheticTruthRig());
  // What every calibrator writes (zhang, selfcal): seconds per stage under timings_s.
  cal.info = {{"method", "zhang"},
              {"timings_s", {{"detection", 1.25}, {"solve", 2.5}, {"total", 4.0}}}};
  WriteCalDir(tmp / "timed", cal, false);
  const std::string html = EvalOneFrameReport(tmp, "--cal timed=" + (tmp / "timed"));
  RequireValidSummary(tmp / "eval/summary.json");
  const nlohmann::json s = nlohmann::json::parse(ReadText(tmp / "eval/summary.json"));
  const nlohmann::json& timed = s["calibrations"]["timed"];
  REQUIRE(timed.contains("calibration_timings"));
  CHECK(timed["calibration_timings"]["solve"] == 2.5);
  CHECK(timed["calibration_timings"]["total"] == 4.0);
  CHECK(timed["method"] == "zhang");
  CHECK_FALSE(s["calibrations"]["truth"].contains("calibration_timings"));
  CHECK(html.find("Calibration timings") != std::string::npos);
  CHECK(html.find("<th>detection</th>") != std::string::npos);
  CHECK(html.find("<td>2.50 s</td>") != std::string::npos);
}

TEST_CASE(
    "report: a summary.json that does not match the schema exits 2 naming the file and the key",
    "[eval][integration][badinput]") {
  test::TempDir tmp("report-schema");
  test::SyntheticOptions so;
  so.frames = 1;
  so.with_nav = false;
  test::WriteSyntheticSession(tmp / "session", so);
  REQUIRE(test::RunCli("eval --session " + (tmp / "session") + " --out " + (tmp / "eval") +
                       " --num-disparities 64")
              .exit_code == 0);
  nlohmann::json s = nlohmann::json::parse(ReadText(tmp / "eval/summary.json"));
  s["calibrations"]["truth"]["rectification"]["matches"] = "many";
  std::ofstream(tmp / "eval/summary.json") << s.dump(2);
  const auto res = test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "r.html"));
  INFO(res.output);
  CHECK(res.exit_code == 2);
  CHECK(res.output.find(tmp / "eval/summary.json") != std::string::npos);
  CHECK(res.output.find("calibrations/truth/rectification/matches") != std::string::npos);
  CHECK(!fs::exists(tmp / "r.html"));
}

TEST_CASE("eval: an output that cannot be written exits 1 naming the file", "[eval][integration]") {
  test::TempDir tmp("eval-unwritable");
  test::SyntheticOptions so;
  so.frames = 1;
  so.with_nav = false;
  test::WriteSyntheticSession(tmp / "session", so);
  // A folder where summary.json goes: the temporary file cannot be renamed over it.
  fs::create_directories(tmp / "eval/summary.json/in-the-way");
  const auto res = test::RunCli("eval --session " + (tmp / "session") + " --out " + (tmp / "eval") +
                                " --num-disparities 64 --force");
  INFO(res.output);
  CHECK(res.exit_code == 1);
  CHECK(res.output.find(tmp / "eval/summary.json") != std::string::npos);
  for (const auto& e : fs::directory_iterator(tmp / "eval"))
    CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
}

TEST_CASE("report --eval names the reference's own calibration verdict", "[eval][integration]") {
  test::TempDir tmp("eval-refverdict");
  WriteCalDir(tmp / "reference", test::PerturbedCalibration(test::SyntheticTruthRig()), false);
  // The two keys make_report.py reads of what stereocal calibrate writes beside report.html.
  std::ofstream(tmp / "reference/calibration_report.json")
      << R"({"pass": false, "verdict": {"reasons": [{"message": "the top-left of the right )"
         R"(imager is not covered"}, {"message": "second"}]}})";
  const std::string html = EvalOneFrameReport(tmp, "--cal reference=" + (tmp / "reference"));
  CHECK(html.find("Reference calibration's own verdict: <b class='fail'>FAIL</b>: the top-left "
                  "of the right imager is not covered (and 1 more)") != std::string::npos);
}
