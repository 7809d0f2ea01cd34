// `stereocal calibrate` on bad input (exit codes, messages naming the files) and on a short
// simulated onshore session compared with the simulator's truth.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>

#include "core/calibration_io.h"
#include "core/session.h"
#include "tests/test_util.h"
#include "tests/zhang/session_util.h"

using namespace stereocal;
using test::RunCli;
using test::TempDir;
namespace fs = std::filesystem;

TEST_CASE("calibrate: no board in any image is exit 2 and lists the images", "[zhang][cli]") {
  TempDir tmp("zhang-cli");
  // The Sony images show a 4x6 board; ask for 9x6.
  test::MakeSession(tmp / "s", {test::SonyImages()}, 640, 480, test::Chessboard(9, 6, 0.03));
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                        " --detector classic --quiet");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output,
             Catch::Contains("no chessboard:9x6:0.03 board found in any of the 13 images"));
  CHECK_THAT(r.output, Catch::Contains("frame01.jpg"));
  CHECK_THAT(r.output, Catch::Contains("frame13.jpg"));
  CHECK_FALSE(fs::exists(tmp / "cal"));
}

TEST_CASE("calibrate: fewer than 3 usable views is exit 2", "[zhang][cli]") {
  TempDir tmp("zhang-cli");
  auto images = test::OpenCvStereoImages("left");
  images.resize(2);
  test::MakeSession(tmp / "s", {images}, 640, 480, test::Chessboard(9, 6, 1.0));
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                        " --detector classic --quiet");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("only 2 of 2 images show the board"));
  CHECK_FALSE(fs::exists(tmp / "cal"));
}

TEST_CASE("calibrate: mixed image sizes is exit 2 naming the file", "[zhang][cli]") {
  TempDir tmp("zhang-cli");
  auto images = test::OpenCvStereoImages("left");
  cv::Mat small;
  cv::resize(cv::imread(images[4], cv::IMREAD_GRAYSCALE), small, cv::Size(320, 240));
  const std::string odd = tmp / "odd-size.png";
  cv::imwrite(odd, small);
  images[4] = odd;
  test::MakeSession(tmp / "s", {images}, 640, 480, test::Chessboard(9, 6, 1.0));
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                        " --detector classic --quiet");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("odd-size.png: image size 320x240 differs"));
  CHECK_FALSE(fs::exists(tmp / "cal"));
}

TEST_CASE("calibrate: a square size that does not match the rig is exit 2", "[zhang][cli]") {
  TempDir tmp("zhang-cli");
  // OpenCV's stereo pairs are about 3.33 squares apart: with 25 mm squares that is 0.083 m.
  // A board given as 1 m squares then implies a 3.3 m baseline, against session.yaml's 0.083.
  test::MakeSession(tmp / "s",
                    {test::OpenCvStereoImages("left"), test::OpenCvStereoImages("right")}, 640, 480,
                    test::Chessboard(9, 6, 1.0), 0.083);
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                        " --detector classic --backend opencv --quiet");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("does not match the images"));
  CHECK_FALSE(fs::exists(tmp / "cal"));
  // The right square size passes the check.
  const auto ok =
      RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
             " --detector classic --backend opencv --board chessboard:9x6:0.025 --quiet");
  INFO(ok.output);
  CHECK(ok.exit_code == 0);
}

TEST_CASE("calibrate: a failed solve is exit 1 and writes no CALDIR", "[zhang][cli]") {
  TempDir tmp("zhang-cli");
  test::MakeSession(tmp / "s", {test::OpenCvStereoImages("left")}, 640, 480,
                    test::Chessboard(9, 6, 1.0));
  // An RMS bound no real solve meets stands for a solve that did not converge.
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                        " --detector classic --max-rms 0.01 --quiet");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("did not converge"));
  CHECK_FALSE(fs::exists(tmp / "cal"));
}

TEST_CASE("calibrate: refuses to overwrite without --force, --json, bad options", "[zhang][cli]") {
  TempDir tmp("zhang-cli");
  test::MakeSession(tmp / "s", {test::OpenCvStereoImages("left")}, 640, 480,
                    test::Chessboard(9, 6, 1.0));
  const std::string base = "calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                           " --detector classic --quiet";
  const auto first = RunCli(base + " --json");
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  // stdout is JSON (stderr is empty with --quiet).
  const auto j = nlohmann::json::parse(first.output);
  CHECK(j["backend"] == "mrcal");
  CHECK(j["timings_s"].contains("detection"));
  CHECK(j["timings_s"].contains("solve.distortion"));
  CHECK(fs::exists(tmp / "cal/corners.vnl"));
  CHECK(fs::exists(tmp / "cal/left.cameramodel"));
  const auto again = RunCli(base);
  CHECK(again.exit_code == 2);
  CHECK(RunCli(base + " --force").exit_code == 0);
  CHECK(RunCli(base + " --force --backend ceres").exit_code == 2);
  CHECK(RunCli(base + " --force --lensmodel LENSMODEL_FOO").exit_code == 2);
  CHECK(RunCli(base + " --force --board chessboard:9x6").exit_code == 2);
  CHECK(RunCli(base + " --force --detector fast").exit_code == 2);
  CHECK(RunCli("calibrate --session " + (tmp / "nothing") + " --out " + (tmp / "c2")).exit_code ==
        2);
}

TEST_CASE("calibrate: short simulated onshore session against the simulator's truth",
          "[zhang][cli][sim]") {
  TempDir tmp("zhang-onshore");
  // 24 of the preset's 40 pairs keep the test short; the full-session figures (tighter) come
  // from bench/bench_calibrate.sh.
  const auto sim = RunCli("simulate --preset onshore --frames 24 --quiet --out " + (tmp / "s"));
  INFO(sim.output);
  REQUIRE(sim.exit_code == 0);
  const auto r =
      RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") + " --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Calibration cal = ReadCalDir(tmp / "cal");
  const MrcalCameraModel tl = ReadMrcalCameraModel(tmp / "s/truth/left.cameramodel");
  const MrcalCameraModel tr = ReadMrcalCameraModel(tmp / "s/truth/right.cameramodel");
  REQUIRE(cal.has_right);
  const Rigid3 true_right_from_left = tr.cam_from_ref * tl.cam_from_ref.Inverse();
  for (const auto& [est, tru] :
       {std::pair{cal.rig.left, tl.camera}, std::pair{cal.rig.right, tr.camera}}) {
    CHECK(std::abs(est.fx() / tru.fx() - 1) < 0.001);
    CHECK(std::abs(est.fy() / tru.fy() - 1) < 0.001);
    CHECK(std::hypot(est.cx() - tru.cx(), est.cy() - tru.cy()) < 1.5);
  }
  const double rot_deg =
      RotationAngleBetween(cal.rig.right_from_left.rotation, true_right_from_left.rotation) * 180 /
      M_PI;
  CHECK(rot_deg < 0.02);
  CHECK(std::abs(cal.rig.Baseline() - true_right_from_left.translation.norm()) < 0.005);
  // Median projection difference (mrcal's method, mrcal's own implementation) to the truth.
  const std::string script = tmp / "pd.py";
  {
    std::ofstream f(script);
    f << "import sys, numpy as np, mrcal\n"
         "for a, b in ((sys.argv[1] + '/left.cameramodel', sys.argv[2] + '/left.cameramodel'),\n"
         "             (sys.argv[1] + '/right.cameramodel', sys.argv[2] + '/right.cameramodel')):\n"
         "    d = mrcal.projection_diff((mrcal.cameramodel(a), mrcal.cameramodel(b)), "
         "gridn_width=40,"
         " use_uncertainties=False)[0]\n"
         "    print(np.median(d))\n";
  }
  const auto pd = test::Run(std::string(STEREOCAL_PYTHON) + " " + script + " " + (tmp / "cal") +
                            " " + (tmp / "s/truth"));
  INFO(pd.output);
  REQUIRE(pd.exit_code == 0);
  std::istringstream in(pd.output);
  double median_left = 1e9, median_right = 1e9;
  in >> median_left >> median_right;
  CHECK(median_left < 0.1);
  CHECK(median_right < 0.1);
  // Residuals consistent with the rendered noise: a few hundredths to a tenth of a pixel.
  std::ifstream jf(tmp / "cal/calibration.json");
  const auto info = nlohmann::json::parse(jf);
  CHECK(info["residuals"]["rms_px"].get<double>() < 0.2);
  CHECK(info["residuals"]["rms_px"].get<double>() > 0.01);
}

TEST_CASE("calibrate: AprilTag grid on a short simulated onshore session, opencv backend",
          "[zhang][cli][sim]") {
  TempDir tmp("zhang-april");
  // The onshore preset with its board replaced by a 6x3 AprilTag grid (tag36h11, 0.4 m tags,
  // gap 0.25 of a tag: not a regular grid, so mrcal refuses it and opencv solves it).
  std::ifstream in(test::SourcePath("scenarios/onshore.yaml"));
  REQUIRE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  std::string scenario = std::regex_replace(
      text.str(), std::regex("\n  board: \\{[^\n]*\\}"),
      "\n  board: {type: apriltag-grid, tags: [6, 3], tag_size_m: 0.4, tag_spacing: 0.25}");
  scenario = std::regex_replace(scenario, std::regex("\nrig: rig.yaml"),
                                "\nrig: " + test::SourcePath("scenarios/rig.yaml"));
  REQUIRE(scenario.find("apriltag-grid") != std::string::npos);
  {
    std::ofstream f(tmp / "april.yaml");
    f << scenario;
  }
  const auto sim = RunCli("simulate --scenario " + (tmp / "april.yaml") +
                          " --frames 10 --quiet --out " + (tmp / "s"));
  INFO(sim.output);
  REQUIRE(sim.exit_code == 0);
  const auto refused =
      RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "c1") + " --quiet");
  CHECK(refused.exit_code == 2);
  CHECK_THAT(refused.output, Catch::Contains("use --backend opencv"));
  const auto r = RunCli("calibrate --session " + (tmp / "s") + " --out " + (tmp / "cal") +
                        " --backend opencv --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Calibration cal = ReadCalDir(tmp / "cal");
  const MrcalCameraModel tl = ReadMrcalCameraModel(tmp / "s/truth/left.cameramodel");
  const MrcalCameraModel tr = ReadMrcalCameraModel(tmp / "s/truth/right.cameramodel");
  CHECK(std::abs(cal.rig.left.fx() / tl.camera.fx() - 1) < 0.002);
  CHECK(std::abs(cal.rig.right.fx() / tr.camera.fx() - 1) < 0.002);
  CHECK(std::hypot(cal.rig.left.cx() - tl.camera.cx(), cal.rig.left.cy() - tl.camera.cy()) < 3);
  const Rigid3 truth = tr.cam_from_ref * tl.cam_from_ref.Inverse();
  CHECK(std::abs(cal.rig.Baseline() - truth.translation.norm()) < 0.01);
  CHECK(RotationAngleBetween(cal.rig.right_from_left.rotation, truth.rotation) * 180 / M_PI < 0.05);
}
