// The reference calibration's report (`stereocal calibrate` -> report.html +
// calibration_report.json, `stereocal report --cal`): its sections, its schema, its figures
// against mrcal's own computation, and the verdict on a session that never reaches the imager's
// edges.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "tests/test_util.h"

using namespace stereocal;
using test::RunCli;
using test::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kThresholds = test::SourcePath("report/calreport_thresholds.yaml");

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  return nlohmann::json::parse(in);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The onshore preset with every board corner at least `margin_px` inside both images.
std::string OnshoreScenario(const TempDir& tmp, int margin_px) {
  std::string text = ReadText(test::SourcePath("scenarios/onshore.yaml"));
  text = std::regex_replace(text, std::regex("\nrig: rig.yaml"),
                            "\nrig: " + test::SourcePath("scenarios/rig.yaml"));
  text = std::regex_replace(text, std::regex("margin_px: 12"),
                            "margin_px: " + std::to_string(margin_px));
  REQUIRE(text.find("margin_px: " + std::to_string(margin_px)) != std::string::npos);
  return test::WriteFile(tmp / "onshore.yaml", text);
}

void Simulate(const TempDir& tmp, const std::string& scenario, int frames) {
  const auto sim = RunCli("simulate --scenario " + scenario + " --frames " +
                          std::to_string(frames) + " --threads 2 --quiet --out " + (tmp / "s"));
  INFO(sim.output);
  REQUIRE(sim.exit_code == 0);
}

// Runs the CLI (exit 0 required) and returns CALDIR/calibration_report.json, validated against
// its schema.
nlohmann::json RunForReport(const std::string& args, const std::string& caldir) {
  const auto r = RunCli(args);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto v = test::ValidateJson("calibration_report", caldir + "/calibration_report.json");
  INFO(v.output);
  CHECK(v.exit_code == 0);
  return ReadJson(caldir + "/calibration_report.json");
}

bool HasOptimizationInputs(const std::string& model) {
  const auto r = test::Run(std::string(STEREOCAL_PYTHON) +
                           " -c \"import sys, mrcal; sys.exit(mrcal.cameramodel('" + model +
                           "').optimization_inputs() is None)\"");
  return r.exit_code == 0;
}

// A CALDIR whose models carry optimization_inputs: `cal` itself when its models have them, else
// mrcal-calibrate-cameras solved on cal's corners.vnl (the same detections) with cal's
// calibration.json beside it.
std::string CaldirWithOptimizationInputs(const TempDir& tmp, const std::string& cal) {
  if (HasOptimizationInputs(cal + "/left.cameramodel")) return cal;
  const std::string out = tmp / "cal-mrcal";
  fs::create_directories(out + "/solve");
  const auto r =
      test::Run("cd " + (tmp / "") + " && mrcal-calibrate-cameras --corners-cache " + cal +
                "/corners.vnl --lensmodel LENSMODEL_OPENCV5 --focal 1238 --object-spacing 0.15 "
                "--object-width-n 19 --object-height-n 9 --outdir " +
                out + "/solve " + "'" + (tmp / "s") + "/cam0/data/*.png' '" + (tmp / "s") +
                "/cam1/data/*.png'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  fs::copy_file(out + "/solve/camera-0.cameramodel", out + "/left.cameramodel");
  fs::copy_file(out + "/solve/camera-1.cameramodel", out + "/right.cameramodel");
  for (const char* f : {"calibration.json", "corners.vnl"})
    fs::copy_file(cal + "/" + f, out + "/" + f);
  return out;
}

// Independent figures from mrcal: per camera the RMS of mrcal.residuals_chessboard and, at each
// probe of the report, mrcal.projection_uncertainty; printed as "rms|unc SIDE report mrcal".
const char* const kMrcalCheck = R"(import json, sys, numpy as np, mrcal
caldir, rep = sys.argv[1], json.load(open(sys.argv[2]))
for side, c in rep['cameras'].items():
    m = mrcal.cameramodel(f'{caldir}/{side}.cameramodel')
    r = mrcal.residuals_chessboard(m.optimization_inputs(), i_cam=m.icam_intrinsics())
    print('rms', side, c['residuals']['rms_px'], np.sqrt(np.mean(np.sum(r * r, axis=-1))))
    for p in c['probes']:
        v = mrcal.unproject(np.array([p['u_px'], p['v_px']]), *m.intrinsics(), normalize=True)
        inf = p['distance'] == 'at_infinity'
        d = 1.0 if inf else float(p['distance'][3:-2])
        s = mrcal.projection_uncertainty(v * d, model=m, atinfinity=inf, what='worstdirection-stdev')
        print('unc', side, p['sigma_px'], float(s))
)";

}  // namespace

TEST_CASE("calibrate writes the calibration report, its figures equal mrcal",
          "[zhang][cli][sim][report]") {
  TempDir tmp("calreport");
  // 9 poses: one in each cell of the preset's 3 x 3 grid of board positions.
  Simulate(tmp, OnshoreScenario(tmp, 12), 9);
  const std::string cal = tmp / "cal";
  // No --thresholds: the verdict is shown, never fatal.
  RunForReport("calibrate --session " + (tmp / "s") + " --out " + cal + " --quiet", cal);
  const std::string html = ReadText(cal + "/report.html");
  for (const char* id : {"verdict", "residuals", "coverage", "uncertainty", "compare"})
    CHECK(html.find(std::string("<h2 id='") + id + "'>") != std::string::npos);

  // Without optimization_inputs (the OpenCV backend) the report says where its figures come
  // from; its RMS is calibration.json's per-view RMS combined, which must bracket the solver's
  // own total over both cameras.
  const std::string cv = tmp / "cal-opencv";
  const auto fallback = RunForReport(
      "calibrate --session " + (tmp / "s") + " --out " + cv + " --backend opencv --quiet", cv);
  const auto info = ReadJson(cv + "/calibration.json");
  CHECK(fallback["cameras"]["left"]["source"] == "calibration.json");
  CHECK(ReadText(cv + "/report.html").find("This model has no optimization_inputs") !=
        std::string::npos);
  const double l = fallback["cameras"]["left"]["residuals"]["rms_px"].get<double>();
  const double rr = fallback["cameras"]["right"]["residuals"]["rms_px"].get<double>();
  const double total = info["residuals"]["rms_px"].get<double>();
  CHECK(std::min(l, rr) <= total * (1 + 1e-9));
  CHECK(std::max(l, rr) >= total * (1 - 1e-9));

  // With optimization_inputs: RMS and uncertainty against mrcal's own functions.
  const std::string mc = CaldirWithOptimizationInputs(tmp, cal);
  const auto rep = RunForReport(
      "report --cal " + mc + " --session " + (tmp / "s") + " --force --compare " + cal, mc);
  CHECK(rep["cameras"]["right"]["source"] == "optimization_inputs");
  CHECK(rep["compare"]["cameras"]["left"]["median_px"].get<double>() >= 0);
  const std::string script = test::WriteFile(tmp / "check.py", kMrcalCheck);
  const auto check = test::Run(std::string(STEREOCAL_PYTHON) + " " + script + " " + mc + " " + mc +
                               "/calibration_report.json");
  INFO(check.output);
  REQUIRE(check.exit_code == 0);
  std::istringstream lines(check.output);
  std::string what, side;
  double ours = 0, theirs = 0;
  int rms_checked = 0, unc_checked = 0;
  while (lines >> what >> side >> ours >> theirs) {
    INFO(what << " " << side << ": report " << ours << ", mrcal " << theirs);
    if (what == "rms") {
      CHECK(ours == Approx(theirs).epsilon(1e-6));
      ++rms_checked;
    } else {
      CHECK(ours == Approx(theirs).epsilon(0.10));
      ++unc_checked;
    }
  }
  CHECK(rms_checked == 2);
  CHECK(unc_checked == 2 * 15);
}

TEST_CASE("calibrate --thresholds: a board that never reaches the edges fails the verdict",
          "[zhang][cli][sim][report]") {
  TempDir tmp("calreport-margin");
  // Every corner 250 px inside a 1224 x 1024 imager: the imager's corners are never observed.
  Simulate(tmp, OnshoreScenario(tmp, 250), 9);
  const std::string cal = tmp / "cal";
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + cal +
                        " --quiet --thresholds " + kThresholds);
  INFO(r.output);
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("the top-left of the left imager is not covered"));
  CHECK_THAT(r.output, Catch::Contains("take views with the board in the top-left corner of the"));
  const auto rep = ReadJson(cal + "/calibration_report.json");
  CHECK_FALSE(rep["pass"].get<bool>());
  // The uncovered corner is where the projection is least certain.
  for (const char* side : {"left", "right"}) {
    const auto& u = rep["cameras"][side]["uncertainty_region_max_px"];
    CHECK(u["top-left"].get<double>() > u["centre"].get<double>());
    CHECK(rep["cameras"][side]["coverage"]["regions"]["top-left"].get<double>() < 0.5);
  }
  // `report --cal` on the same CALDIR gives the same verdict and exit code.
  const auto again = RunCli("report --cal " + cal + " --session " + (tmp / "s") +
                            " --force --thresholds " + kThresholds);
  CHECK(again.exit_code == 3);
  // A malformed thresholds file is exit 2 naming it, before any solve.
  const std::string bad = test::WriteFile(tmp / "bad.yaml", "format: x\n");
  const auto refused = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "c2") +
                              " --quiet --thresholds " + bad);
  CHECK(refused.exit_code == 2);
  CHECK_THAT(refused.output, Catch::Contains(bad));
  CHECK_FALSE(fs::exists(tmp / "c2"));
}
