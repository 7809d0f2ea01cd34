// stereocal selfcal bad-input errors through the CLI (exit codes and messages).
#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/calibration_io.h"
#include "core/navigation.h"
#include "core/session.h"
#include "tests/selfcal/check_schema.h"
#include "tests/selfcal/synthetic.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::RunCli;
using stereocal::test::TempDir;

namespace {
// A tiny session: 3 grey stereo pairs of `w` x `h`, nav optional (covering `nav_seconds`).
void WriteSession(const std::string& dir, int w, int h, double nav_seconds) {
  SessionInfo info;
  info.width = w;
  info.height = h;
  info.baseline_m = 1.8;
  info.body_from_cam0 = selfcal::test::BodyFromCam0();
  SessionWriter sw(dir, info, true);
  const cv::Mat img(h, w, CV_8UC1, cv::Scalar(90));
  const int64_t t0 = 1'700'000'000'000'000'000;
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 2; ++c) cv::imwrite(sw.AddImage(c, t0 + k * 1'000'000'000LL), img);
  if (nav_seconds > 0) {
    std::vector<NavSample> nav;
    for (int i = 0; i <= static_cast<int>(nav_seconds * 10); ++i) {
      NavSample s;
      s.t_ns = t0 - 500'000'000 + i * 100'000'000LL;
      s.lat_deg = 63.43;
      s.lon_deg = 10.39 + i * 1e-6;
      s.std_north = s.std_east = s.std_down = 0.3;
      nav.push_back(s);
    }
    sw.WriteNav(nav);
  }
  sw.Finish();
}
}  // namespace

TEST_CASE("selfcal CLI rejects bad input with exit 2 and a message", "[selfcal]") {
  TempDir tmp("selfcal-cli");
  Calibration cal;
  cal.rig = selfcal::test::TrueRig();
  WriteCalDir(tmp / "init", cal, true);
  selfcal::test::CheckCalibrationSchema(tmp / "init");  // the CALDIR writer's keys alone

  SECTION("missing session") {
    const auto r = RunCli("selfcal --session " + tmp / "nope" + " --init " + tmp / "init" +
                          " --out " + tmp / "out");
    CHECK(r.exit_code == 2);
  }
  SECTION("no navigation") {
    WriteSession(tmp / "s", 1224, 1024, 0);
    const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                          tmp / "out");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("nav") != std::string::npos);
  }
  SECTION("navigation not covering the images") {
    WriteSession(tmp / "s", 1224, 1024, 1.2);
    const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                          tmp / "out");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("covers") != std::string::npos);
  }
  SECTION("a pair outside the navigation is left out with a warning, by both methods") {
    // nav0 ends 1.5 s after the first image: the pairs at 0 s and 1 s are inside, 2 s is not.
    WriteSession(tmp / "s", 1224, 1024, 2.0);
    const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                          tmp / "out" + " --temporal-gap 1");
    INFO(r.output);
    CHECK(r.output.find("warning: navigation covers") != std::string::npos);
    CHECK(r.output.find("2 of 3 stereo pairs; left out 1 pair(s)") != std::string::npos);
    // Past the navigation check: the featureless images are what stops it (exit 1, not 2).
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("too few triplets") != std::string::npos);
    const auto e = RunCli("selfcal --method epipolar --session " + tmp / "s" + " --init " +
                          tmp / "init" + " --out " + tmp / "epi");
    INFO(e.output);
    CHECK(e.exit_code == 1);
    CHECK(e.output.find("too few stereo matches") != std::string::npos);
  }
  SECTION("init calibration of another image size") {
    WriteSession(tmp / "s", 640, 512, 5);
    const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                          tmp / "out");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("1224x1024") != std::string::npos);
  }
  SECTION("featureless images: too few triplets, constellation named, no CALDIR") {
    WriteSession(tmp / "s", 1224, 1024, 5);
    const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                          tmp / "out" + " --temporal-gap 1");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("sre1") != std::string::npos);
    CHECK(!std::filesystem::exists(tmp / "out/left.cameramodel"));
    // Images that do not match are a failure for either method, not a "not accepted" answer.
    const auto e = RunCli("selfcal --method epipolar --session " + tmp / "s" + " --init " +
                          tmp / "init" + " --out " + tmp / "epi");
    CHECK(e.exit_code == 1);
    CHECK(e.output.find("too few stereo matches") != std::string::npos);
    CHECK(!std::filesystem::exists(tmp / "epi/left.cameramodel"));
  }
  SECTION("bad options") {
    WriteSession(tmp / "s", 1224, 1024, 5);
    CHECK(RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                 tmp / "out" + " --robust tukey:1")
              .exit_code == 2);
    CHECK(RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                 tmp / "out" + " --free default,nonsense")
              .exit_code == 2);
    CHECK(RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" + " --out " +
                 tmp / "out" + " --features surf")
              .exit_code == 2);
    const auto bad_fraction = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" +
                                     " --out " + tmp / "out" + " --inject-outliers 1.5");
    CHECK(bad_fraction.exit_code == 2);
    CHECK(bad_fraction.output.find("--inject-outliers") != std::string::npos);
    // An enumerated option lists its names (hand-written: docs/selfcal.md), and an enumerator's
    // number is not a name.
    const auto bad_mode = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" +
                                 " --out " + tmp / "out --mode 1");
    CHECK(bad_mode.exit_code == 2);
    CHECK(bad_mode.output.find("batch,incremental") != std::string::npos);
    for (const std::string bad :
         {"--detect-scale 0.1", "--refine-window 3", "--systematic-px -0.01",
          "--nav-error attitude_sigma_deg=0", "--nav-error attitude_tau_s=10,20",
          "--nav-error position_sigma_m=0.1,0.1", "--nav-error heading_sigma=1",
          "--nav-error position_tau_s", "--mode filter", "--nav-prior brownian", "--focal-prior 0",
          "--features 1"}) {
      const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "init" +
                            " --out " + tmp / "out " + bad);
      INFO(bad << ": " << r.output);
      CHECK(r.exit_code == 2);
      CHECK(r.output.find(bad.substr(0, bad.find(' '))) != std::string::npos);
    }
  }
}
