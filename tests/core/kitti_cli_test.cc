// stereocal import-kitti through the CLI on the hand-made drive (kitti_fixture.h): the session
// (times, nav0 against hand values, lidar0, body_from_cam0, pair tolerance), both calib layouts,
// --frames, --calib-out (validated against the calibration schema), --force, and bad input.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/calibration_io.h"
#include "core/session.h"
#include "tests/core/kitti_fixture.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;
namespace fx = stereocal::test::kitti_fixture;
using stereocal::test::RunCli;
using stereocal::test::TempDir;

namespace {
constexpr double kPi = 3.14159265358979323846;
// 2011-09-26 13:04:32.35 CEST = 11:04:32.35 UTC.
constexpr int64_t kLeft0Ns = 1317035072350000000;
}  // namespace

TEST_CASE("import-kitti writes a session from a KITTI raw drive", "[kitti][cli]") {
  TempDir tmp("kitti-cli");
  const std::string drive = fx::WriteDrive(tmp / "2011_09_26");
  const std::string s = tmp / "s";
  auto r = RunCli("import-kitti --drive " + drive + " --out " + s + " --calib-out " + tmp / "cal");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Session session = Session::Open(s);
  SECTION("cameras, pairs and times") {
    REQUIRE(session.frames(0).size() == fx::kFrames);
    CHECK(session.frames(0)[0].t_ns == kLeft0Ns);
    CHECK(session.frames(1)[1].t_ns == kLeft0Ns + 100'000'000 + 3'000'000);
    // Largest offset 3 ms + 1 ms margin.
    CHECK(*session.info().pair_tolerance_ms == Approx(4.0));
    CHECK(session.Pairs().size() == fx::kFrames);
    CHECK(session.info().baseline_m.value() == Approx(0.5));
    CHECK(session.info().body_from_cam0->translation.isApprox(Eigen::Vector3d(1.2, 0, -0.6)));
    // Copied as they are.
    std::ifstream a(drive + "/image_00/data/" + fx::FrameName(2, "png"), std::ios::binary);
    std::ifstream b(session.frames(0)[2].path, std::ios::binary);
    CHECK(std::string(std::istreambuf_iterator<char>(a), {}) ==
          std::string(std::istreambuf_iterator<char>(b), {}));
  }
  SECTION("nav0") {
    const NavTrack nav = session.LoadNav();
    REQUIRE(nav.samples().size() == fx::kFrames);
    CHECK(nav.begin_ns() == kLeft0Ns - 2'000'000);
    CHECK(nav.samples()[0].yaw == Approx(kPi / 2 - fx::kYawEnu));
    CHECK(nav.samples()[0].pitch == Approx(-fx::kPitch));
    CHECK(nav.samples()[0].roll == Approx(fx::kRoll));
    // 0.3 s at 10 m/s along heading 0.3 rad north of east.
    const Eigen::Vector3d p = nav.PositionNed(nav.end_ns());
    CHECK(p.x() == Approx(3 * std::sin(fx::kYawEnu)).margin(1e-6));
    CHECK(p.y() == Approx(3 * std::cos(fx::kYawEnu)).margin(1e-6));
    CHECK(std::abs(p.z()) < 1e-5);
    // The last left image is 2 ms after the last OXTS packet: inspect warns, selfcal leaves it.
    const auto inspect = RunCli("inspect --session " + s);
    CHECK(inspect.exit_code == 0);
    CHECK(inspect.output.find("covers only 3 of 4") != std::string::npos);
    CHECK(inspect.output.find("lidar0: 4 depth maps in cam0") != std::string::npos);
  }
  SECTION("lidar0") {
    const std::vector<LidarScan> scans = session.LidarScans();
    REQUIRE(scans.size() == fx::kFrames);
    CHECK(scans[1].timestamp_ns == session.frames(0)[1].t_ns);
    const cv::Mat depth = Session::LoadLidarDepth(scans[0].path);
    CHECK(depth.cols == fx::kWidth);
    CHECK(depth.rows == fx::kHeight);
    CHECK(depth.at<float>(10, 23) == 2509.0f / 256.0f);  // kitti_test.cc has the working
    CHECK(cv::countNonZero(depth) == 1);
  }
  SECTION("the CALDIR") {
    const Calibration cal = ReadCalDir(tmp / "cal");
    CHECK(cal.rig.left.lens == LensModel::kPinhole);
    CHECK(cal.rig.right.intrinsics == std::vector<double>{50, 50, 20, 15});
    CHECK(cal.rig.Baseline() == Approx(0.5));
    const auto v = test::ValidateJson("calibration", tmp / "cal/calibration.json");
    INFO(v.output);
    CHECK(v.exit_code == 0);
    const CalibrationInfo info = ParseCalibrationInfo(cal.info);
    REQUIRE(info.state);
    CHECK(info.state->SigmaOf("left.fx").value() == Approx(0.003 * 50));
  }
  SECTION("no overwrite without --force; --force replaces") {
    r = RunCli("import-kitti --drive " + drive + " --out " + s);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("--force") != std::string::npos);
    r = RunCli("import-kitti --drive " + drive + " --out " + tmp / "s2" + " --calib-out " +
               tmp / "cal");
    CHECK(r.exit_code == 2);
    CHECK_FALSE(fs::exists(tmp / "s2/session.yaml"));
    r = RunCli("import-kitti --drive " + drive + " --out " + s + " --frames 1:2 --pair colour" +
               " --force");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const Session colour = Session::Open(s);
    CHECK(colour.frames(0).size() == 2);
    CHECK(colour.frames(0)[0].t_ns == kLeft0Ns + 100'000'000 - 6'000'000);
  }
}

TEST_CASE("import-kitti: calib files in the drive folder, bad input exits 2 naming the file",
          "[kitti][cli]") {
  TempDir tmp("kitti-cli-bad");
  const std::string drive = fx::WriteDrive(tmp / "date");
  SECTION("calib files inside the drive folder") {
    for (const char* f : {"calib_cam_to_cam.txt", "calib_velo_to_cam.txt", "calib_imu_to_velo.txt"})
      fs::rename(tmp / "date/" + f, drive + "/" + f);
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + tmp / "s");
    INFO(r.output);
    CHECK(r.exit_code == 0);
  }
  SECTION("missing calibration file") {
    fs::remove(tmp / "date/calib_imu_to_velo.txt");
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + tmp / "s");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("calib_imu_to_velo.txt") != std::string::npos);
    CHECK_FALSE(fs::exists(tmp / "s"));
  }
  SECTION("missing OXTS packet") {
    const std::string packet = drive + "/oxts/data/" + fx::FrameName(2, "txt");
    fs::remove(packet);
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + tmp / "s");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(packet) != std::string::npos);
  }
  SECTION("NaN in an OXTS packet") {
    const std::string packet = drive + "/oxts/data/" + fx::FrameName(1, "txt");
    std::string line = fx::OxtsLine(1);
    line.replace(line.find(" 0.1 "), 5, " nan ");  // roll
    test::WriteFile(packet, line);
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + tmp / "s");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(packet) != std::string::npos);
    CHECK(r.output.find("roll") != std::string::npos);
  }
  SECTION("bad options and streams") {
    CHECK(RunCli("import-kitti --drive " + tmp / "nope" + " --out " + tmp / "s").exit_code == 2);
    test::WriteFile(tmp / "drive.zip", "PK");
    const auto zip = RunCli("import-kitti --drive " + tmp / "drive.zip" + " --out " + tmp / "s");
    CHECK(zip.exit_code == 2);
    CHECK(zip.output.find("unzip") != std::string::npos);
    CHECK(RunCli("import-kitti --drive " + drive + " --out " + tmp / "s --pair red").exit_code ==
          2);
    const auto frames =
        RunCli("import-kitti --drive " + drive + " --out " + tmp / "s --frames 2:9");
    CHECK(frames.exit_code == 2);
    CHECK(frames.output.find("--frames") != std::string::npos);
    test::WriteFile(drive + "/image_01/timestamps.txt", fx::TimeText(0, 0) + "\n");
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + tmp / "s");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("image_01/timestamps.txt") != std::string::npos);
  }
}
