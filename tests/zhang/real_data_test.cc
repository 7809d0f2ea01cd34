// Real images with published answers (tests/data/*/README.md), through `stereocal calibrate`:
// OpenCV's calibration test answer, mrcal's own tool on our corners.vnl, BoofCV's fit.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "core/calibration_io.h"
#include "tests/test_util.h"
#include "tests/zhang/session_util.h"

using namespace stereocal;
using test::RunCli;
using test::TempDir;

namespace {

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream f(path);
  REQUIRE(f.good());
  return nlohmann::json::parse(f);
}

}  // namespace

TEST_CASE("OpenCV stereo chessboard, left: OpenCV's published RMS 0.196 and fx 532.8",
          "[zhang][data]") {
  TempDir tmp("zhang-opencv");
  test::MakeSession(tmp / "session", {test::OpenCvStereoImages("left")}, 640, 480,
                    test::Chessboard(9, 6, 1.0));
  const auto r =
      RunCli("calibrate --session " + (tmp / "session") + " --out " + (tmp / "cal") +
             " --backend opencv --detector classic --lensmodel LENSMODEL_OPENCV5 --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto info = ReadJson(tmp / "cal/calibration.json");
  CHECK(info["images"]["used"] == 13);
  CHECK(info["residuals"]["rms_px"].get<double>() == Approx(0.19633).margin(0.01));
  const Calibration cal = ReadCalDir(tmp / "cal");
  CHECK_FALSE(cal.has_right);
  CHECK(cal.rig.left.fx() == Approx(532.810).margin(0.5));
  CHECK(cal.rig.left.fy() == Approx(532.933).margin(0.5));
  CHECK(cal.rig.left.cx() == Approx(342.495).margin(0.5));
  CHECK(cal.rig.left.cy() == Approx(233.888).margin(0.5));
  // Distortion against OpenCV's published one (tests/data/opencv_stereo_chess/README.md; Debian's
  // OpenCV 4.6): measured L1 distance 0.0057; checked with a margin of 1.75.
  const double published[5] = {-0.28133, 0.029113, 0.0012123, -0.00014083, 0.15487};
  double l1 = 0;
  for (int i = 0; i < 5; ++i) l1 += std::abs(cal.rig.left.intrinsics[4 + i] - published[i]);
  CHECK(l1 < 0.01);
  // 1-sigma present and plausible for fx.
  const auto& names = info["state"]["names"];
  REQUIRE(names[0] == "left.fx");
  const double sfx = info["state"]["sigma"][0].get<double>();
  CHECK(sfx > 0.05);
  CHECK(sfx < 5);
}

TEST_CASE("mrcal backend agrees with mrcal-calibrate-cameras run on our corners.vnl",
          "[zhang][data]") {
  TempDir tmp("zhang-mrcal");
  test::MakeSession(tmp / "session", {test::OpenCvStereoImages("left")}, 640, 480,
                    test::Chessboard(9, 6, 1.0));
  const auto r =
      RunCli("calibrate --session " + (tmp / "session") + " --out " + (tmp / "cal") +
             " --backend mrcal --detector classic --lensmodel LENSMODEL_OPENCV5 --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto info = ReadJson(tmp / "cal/calibration.json");
  const Calibration cal = ReadCalDir(tmp / "cal");
  // mrcal's own tool on exactly our detections.
  const std::string cmd = "cd " + tmp.path() + " && " + STEREOCAL_PYTHON +
                          " /usr/bin/mrcal-calibrate-cameras --corners-cache cal/corners.vnl"
                          " --lensmodel LENSMODEL_OPENCV5 --focal 530 --object-spacing 1"
                          " --object-width-n 9 --object-height-n 6 --outdir . 'left*.jpg'";
  const auto m = test::Run(cmd);
  INFO(m.output);
  REQUIRE(m.exit_code == 0);
  std::smatch match;
  std::string last_rms;
  std::string::const_iterator it = m.output.begin();
  while (std::regex_search(it, m.output.cend(), match, std::regex("## RMS error: ([0-9.eE+-]+)"))) {
    last_rms = match[1];
    it = match.suffix().first;
  }
  REQUIRE_FALSE(last_rms.empty());
  const double mrcal_tool_rms = std::stod(last_rms);
  CHECK(info["residuals"]["backend_rms_px"].get<double>() == Approx(mrcal_tool_rms).margin(0.01));
  const MrcalCameraModel tool = ReadMrcalCameraModel(tmp / "camera-0.cameramodel");
  CHECK(cal.rig.left.fx() == Approx(tool.camera.fx()).margin(0.1));
  CHECK(cal.rig.left.fy() == Approx(tool.camera.fy()).margin(0.1));
  CHECK(cal.rig.left.cx() == Approx(tool.camera.cx()).margin(0.1));
  CHECK(cal.rig.left.cy() == Approx(tool.camera.cy()).margin(0.1));
}

TEST_CASE("OpenCV stereo pairs: a stereo solve with a plausible baseline", "[zhang][data]") {
  TempDir tmp("zhang-stereo");
  test::MakeSession(tmp / "session",
                    {test::OpenCvStereoImages("left"), test::OpenCvStereoImages("right")}, 640, 480,
                    test::Chessboard(9, 6, 1.0));
  for (const std::string backend : {"mrcal", "opencv"}) {
    INFO(backend);
    const auto r =
        RunCli("calibrate --session " + (tmp / "session") + " --out " + (tmp / ("cal-" + backend)) +
               " --backend " + backend + " --detector classic --quiet");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const Calibration cal = ReadCalDir(tmp / ("cal-" + backend));
    REQUIRE(cal.has_right);
    // The stereo_calib sample's rig: cameras side by side about 3.3 squares apart, right of left.
    CHECK(cal.rig.right_from_left.translation.x() < -2.5);
    CHECK(cal.rig.right_from_left.translation.x() > -4.0);
    CHECK(cal.rig.left.fx() == Approx(533).margin(5));
    CHECK(cal.rig.right.fx() == Approx(533).margin(8));
  }
}

TEST_CASE("BoofCV Sony set: fx within 1 percent of BoofCV's fit", "[zhang][data]") {
  TempDir tmp("zhang-sony");
  test::MakeSession(tmp / "session", {test::SonyImages()}, 640, 480, test::Chessboard(4, 6, 0.03));
  // BoofCV's model: 2 radial coefficients, no tangential, zero skew (info.txt).
  const auto r = RunCli("calibrate --session " + (tmp / "session") + " --out " + (tmp / "cal") +
                        " --backend opencv --lensmodel LENSMODEL_OPENCV4 --radial-only --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Calibration cal = ReadCalDir(tmp / "cal");
  CHECK(std::abs(cal.rig.left.fx() / 701.01 - 1) < 0.01);
  CHECK(std::abs(cal.rig.left.fy() / 698.65 - 1) < 0.01);
  CHECK(cal.rig.left.intrinsics[4] == Approx(-0.2556).margin(0.03));
}
