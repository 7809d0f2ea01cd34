// stereocal import-kitti on the hand-made extract drive (kitti_extract_fixture.h): the rectified
// images against OpenCV's own remap of the raw files and against the pattern they were made
// from, the refusal without timestamps (exit 2 naming the file), the nominal OXTS timing and
// its offset, the scans by image index, and the frame without a right image left out.
#include <catch2/catch.hpp>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "core/session.h"
#include "tests/core/kitti_extract_fixture.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;
namespace fx = stereocal::test::kitti_fixture;
namespace ex = stereocal::test::kitti_extract_fixture;
using stereocal::test::RunCli;
using stereocal::test::TempDir;

namespace {

// 2011-09-26 13:04:32.35 CEST = 11:04:32.35 UTC (kitti_cli_test.cc).
constexpr int64_t kLeft0Ns = 1317035072350000000;
const std::string kTiming = " --oxts-timing nominal --lidar-timing image-index";

// OpenCV's rectification of camera n's raw image, computed here from the fixture's constants.
cv::Mat OpenCvRectified(const std::string& raw_path, int n) {
  const ex::RawCamera c = ex::Camera(n);
  cv::Mat map_x, map_y, out;
  cv::initUndistortRectifyMap(c.k, c.d, c.r_rect, c.k_rect, cv::Size(fx::kWidth, fx::kHeight),
                              CV_32FC1, map_x, map_y);
  cv::remap(cv::imread(raw_path, cv::IMREAD_UNCHANGED), out, map_x, map_y, cv::INTER_LINEAR);
  return out;
}

// Largest |image - pattern| over the pixels 3 px inside the rectified image.
double MaxPatternError(const cv::Mat& image, int k) {
  double worst = 0;
  for (int v = 3; v < image.rows - 3; ++v)
    for (int u = 3; u < image.cols - 3; ++u)
      worst = std::max(worst, std::abs(image.at<uint8_t>(v, u) - ex::Pattern(u, v, k)));
  return worst;
}

}  // namespace

TEST_CASE("import-kitti reads an extract drive", "[kitti][cli]") {
  TempDir tmp("kitti-extract");
  const std::string drive = ex::WriteDrive(tmp / "2011_09_26");
  const std::string s = tmp / "s";
  SECTION("refused without the timestamps, naming the file") {
    auto r = RunCli("import-kitti --drive " + drive + " --out " + s);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(drive + "/oxts/timestamps.txt: missing") != std::string::npos);
    CHECK(r.output.find("--oxts-timing nominal") != std::string::npos);
    r = RunCli("import-kitti --drive " + drive + " --out " + s + " --oxts-timing nominal");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(drive + "/velodyne_points/timestamps.txt: missing") != std::string::npos);
    CHECK_FALSE(fs::exists(s));
    r = RunCli("import-kitti --drive " + drive + " --out " + s + " --layout sync" + kTiming);
    CHECK(r.exit_code == 2);
  }
  SECTION("a raw calibration key missing: exit 2 naming the file and the key") {
    std::string cal = ex::CamToCam();
    const size_t d01 = cal.find("D_01:");
    cal.erase(d01, cal.find('\n', d01) - d01 + 1);
    test::WriteFile(tmp / "2011_09_26/calib_cam_to_cam.txt", cal);
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + s + kTiming);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("calib_cam_to_cam.txt: key 'D_01' is missing") != std::string::npos);
    CHECK_FALSE(fs::exists(s));
  }
  SECTION("rectified images, frames, nav0 and lidar0") {
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + s + kTiming);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find("extract layout") != std::string::npos);
    const Session session = Session::Open(s);
    // Frame 3 has no right image: left out.
    REQUIRE(session.frames(0).size() == ex::kFrames - 1);
    REQUIRE(session.Pairs().size() == ex::kFrames - 1);
    CHECK(session.frames(0)[3].t_ns == kLeft0Ns + 400'000'000);
    CHECK(session.info().source.find("--oxts-timing nominal") != std::string::npos);
    for (int n = 0; n < 2; ++n) {
      const cv::Mat imported = cv::imread(session.frames(n)[1].path, cv::IMREAD_UNCHANGED);
      const std::string raw =
          drive + "/image_0" + std::to_string(n) + "/data/" + fx::FrameName(1, "png");
      REQUIRE(imported.size() == cv::Size(fx::kWidth, fx::kHeight));
      CHECK(cv::norm(imported, OpenCvRectified(raw, n), cv::NORM_INF) <= 1);
      // Rounding in the raw image and bilinear interpolation: about a grey level.
      CHECK(MaxPatternError(imported, 1) < 3);
    }
    // Nominal timing: packet i at the first left image + i * 10 ms. The packets were written
    // along the track at i * 10 ms, so nav0 is at 10 m/s * 0.2 s = 2 m 0.2 s after the first image.
    const NavTrack nav = session.LoadNav();
    REQUIRE(nav.samples().size() == ex::PacketIndices().size());
    CHECK(nav.samples()[1].t_ns == kLeft0Ns + 20'000'000);
    const Eigen::Vector3d p = nav.PositionNed(kLeft0Ns + 200'000'000);
    CHECK(p.x() == Approx(2 * std::sin(fx::kYawEnu)).margin(1e-4));
    CHECK(p.y() == Approx(2 * std::cos(fx::kYawEnu)).margin(1e-4));
    // Scans 1 and 4 at their frames' left images; scan 3's frame is left out.
    const std::vector<LidarScan> scans = session.LidarScans();
    REQUIRE(scans.size() == 2);
    CHECK(scans[0].timestamp_ns == kLeft0Ns + 100'000'000);
    CHECK(scans[1].timestamp_ns == kLeft0Ns + 400'000'000);
    // With R_rect_00 = I the nearer point (10, 1, 0.5) is at camera (-1, -0.6, 9.8): pixel
    // (50 * -1 / 9.8 + 20, 50 * -0.6 / 9.8 + 15) = (14.90, 11.94) -> column 15, row 12.
    const cv::Mat depth = Session::LoadLidarDepth(scans[0].path);
    CHECK(depth.at<float>(12, 15) == 2509.0f / 256.0f);
    CHECK(cv::countNonZero(depth) == 1);
  }
  SECTION("the measured offsets") {
    const auto r = RunCli("import-kitti --drive " + drive + " --out " + s + kTiming +
                          " --oxts-offset-ms 25 --lidar-index-offset 1");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const Session session = Session::Open(s);
    CHECK(session.LoadNav().samples()[0].t_ns == kLeft0Ns + 25'000'000);
    // Scan 1 -> frame 2, scan 3 -> frame 4, scan 4 -> frame 5 (none).
    const std::vector<LidarScan> scans = session.LidarScans();
    REQUIRE(scans.size() == 2);
    CHECK(scans[0].timestamp_ns == kLeft0Ns + 200'000'000);
    CHECK(scans[1].timestamp_ns == kLeft0Ns + 400'000'000);
  }
  SECTION("timestamps files are used when present") {
    std::string times;
    for (int i = 0; i <= ex::PacketIndices().back(); ++i)
      times += fx::TimeText(0, 10'000 * i + 5'000) + "\n";
    test::WriteFile(drive + "/oxts/timestamps.txt", times);
    const auto r =
        RunCli("import-kitti --drive " + drive + " --out " + s + " --lidar-timing image-index");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(Session::Open(s).LoadNav().samples()[1].t_ns == kLeft0Ns + 25'000'000);
  }
}
