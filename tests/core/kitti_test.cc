// KITTI raw conversion (core/kitti*.cc) on the hand-made fixture (kitti_fixture.h): time stamps,
// the OXTS attitude in NED, the frames from the calibration files, the depth pixels of known
// Velodyne points, and the lidar0 reader. Every expected value is worked out by hand below.
#include "core/kitti.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/session.h"
#include "tests/core/kitti_fixture.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fx = stereocal::test::kitti_fixture;
using stereocal::test::TempDir;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST_CASE("KITTI time stamps are Karlsruhe local time (UTC+2), to the nanosecond", "[kitti]") {
  // 2011-09-26 13:04:32 CEST = 11:04:32 UTC = 1317035072 s (Python calendar.timegm).
  CHECK(kitti::ParseTimestamp("2011-09-26 13:04:32.351950336", "f:1") == 1317035072351950336);
  CHECK(kitti::ParseTimestamp("2011-09-26 13:04:32.5", "f:1") == 1317035072500000000);
  for (const char* bad : {"2011-09-26 13:04:32", "2011/09/26 13:04:32.1", "2011-09-26 13:04:3x.1",
                          "2011-13-26 13:04:32.1", "nan"}) {
    const std::string msg = test::InputErrorOf([&] { kitti::ParseTimestamp(bad, "f.txt:7"); });
    CHECK(msg.find("f.txt:7") != std::string::npos);
  }
}

TEST_CASE("OXTS attitude becomes NED roll, pitch, yaw of the body frame", "[kitti]") {
  kitti::OxtsPacket p;
  p.v[3] = fx::kRoll;
  p.v[4] = fx::kPitch;
  p.v[5] = fx::kYawEnu;
  p.v[23] = fx::kPosAccuracyM;
  const NavSample s = kitti::NavSampleFromOxts(p, 7);
  // nav_from_body = F Rz(y) Ry(p) Rx(r) D with F = ned_from_enu = Rz(90) Rx(180), D = Rx(180):
  // Rx(180) Rz(y) = Rz(-y) Rx(180), Rx(180) Ry(p) = Ry(-p) Rx(180), so = Rz(90 - y) Ry(-p) Rx(r).
  CHECK(s.roll == Approx(fx::kRoll).margin(1e-12));
  CHECK(s.pitch == Approx(-fx::kPitch).margin(1e-12));
  CHECK(s.yaw == Approx(kPi / 2 - fx::kYawEnu).margin(1e-12));
  // The bow in ENU is (cos y cos p, sin y cos p, -sin p) (positive OXTS pitch: front down), so in
  // NED (sin y cos p, cos y cos p, sin p).
  const Eigen::Vector3d bow =
      Rigid3::FromRollPitchYaw(s.roll, s.pitch, s.yaw).RotationMatrix() * Eigen::Vector3d::UnitX();
  CHECK(bow.x() == Approx(std::sin(fx::kYawEnu) * std::cos(fx::kPitch)));
  CHECK(bow.y() == Approx(std::cos(fx::kYawEnu) * std::cos(fx::kPitch)));
  CHECK(bow.z() == Approx(std::sin(fx::kPitch)));
  // Starboard is down when the left side is up (positive OXTS roll).
  const Eigen::Vector3d starboard =
      Rigid3::FromRollPitchYaw(s.roll, s.pitch, s.yaw).RotationMatrix() * Eigen::Vector3d::UnitY();
  CHECK(starboard.z() > 0);
  CHECK(s.std_north == fx::kPosAccuracyM);
  CHECK(s.std_east == fx::kPosAccuracyM);
}

TEST_CASE("The fixture's track agrees with its OXTS velocities and heading", "[kitti]") {
  TempDir tmp("kitti-nav");
  const std::string drive = fx::WriteDrive(tmp.path());
  std::vector<kitti::OxtsPacket> packets;
  std::vector<NavSample> nav;
  for (int k = 0; k < fx::kFrames; ++k) {
    packets.push_back(kitti::ReadOxtsPacket(drive + "/oxts/data/" + fx::FrameName(k, "txt")));
    nav.push_back(kitti::NavSampleFromOxts(packets.back(), 1'000'000'000LL + k * 100'000'000LL));
  }
  const kitti::NavCheck c = kitti::CheckNav(nav, packets);
  CHECK(c.samples == fx::kFrames - 2);
  CHECK(c.velocity_vs_track_mps < 1e-3);
  CHECK(c.heading_vs_track_deg < 1e-3);
  CHECK(c.level_velocity_vs_flu_mps < 1e-3);
  // A heading off by the sign of the yaw would miss the track by 2 * (90 - 17.2) deg.
  for (NavSample& s : nav) s.yaw = -s.yaw;
  CHECK(kitti::CheckNav(nav, packets).heading_vs_track_deg > 100);
}

TEST_CASE("KITTI calibration files give the rig, the mounting and the Velodyne frame", "[kitti]") {
  TempDir tmp("kitti-cal");
  const std::string drive = fx::WriteDrive(tmp.path());
  // The calib files are one folder up (a KITTI download's layout).
  REQUIRE(kitti::FindCalibrationDir(drive) == tmp.path());
  const kitti::CalibrationFiles cal = kitti::ReadCalibration(tmp.path());
  SECTION("rectified pinhole rigs") {
    const StereoRig grey = kitti::RectifiedRig(cal, kitti::Pair::kGrey);
    CHECK(grey.left.intrinsics == std::vector<double>{50, 50, 20, 15});
    CHECK(grey.left.width == fx::kWidth);
    // P_rect_01[0][3] = -f B: B = 25 / 50.
    CHECK(grey.right_from_left.translation.isApprox(Eigen::Vector3d(-0.5, 0, 0)));
    CHECK(grey.right_from_left.rotation.angularDistance(Eigen::Quaterniond::Identity()) == 0);
    // Colour: t2 = K^-1 (5, 1, 0.02) = ((5 - 20 * 0.02) / 50, (1 - 15 * 0.02) / 50, 0.02)
    // = (0.092, 0.014, 0.02); t3 = (-0.4, 0, 0); right_from_left = t3 - t2.
    const StereoRig colour = kitti::RectifiedRig(cal, kitti::Pair::kColour);
    CHECK(colour.right_from_left.translation.isApprox(Eigen::Vector3d(-0.492, -0.014, -0.02)));
  }
  SECTION("body_from_cam0") {
    // The camera centre in the Velodyne frame: -R^T T = (0.2, 0, -0.1); in the IMU frame
    // (x_velo - T_imu_to_velo) (1.2, 0, 0.6); the body flips y and z: (1.2, 0, -0.6).
    const Rigid3 grey = kitti::BodyFromLeft(cal, kitti::Pair::kGrey);
    CHECK(grey.translation.isApprox(Eigen::Vector3d(1.2, 0, -0.6), 1e-12));
    // Camera z (forward) is velodyne x = body x; rectified x = Rz(-90) (1, 0, 0) = unrectified
    // -y (up) = velodyne z = body -z.
    CHECK((grey.RotationMatrix() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
    CHECK((grey.RotationMatrix() * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitZ()));
    // Colour: the cam2 centre is -t2 in the rectified cam0 frame, i.e. rect (-0.092, -0.014,
    // -0.02); rect x is body up, rect y = Rz(-90) (0, 1, 0) = unrectified x = body y, z = x.
    const Rigid3 colour = kitti::BodyFromLeft(cal, kitti::Pair::kColour);
    CHECK(colour.translation.isApprox(Eigen::Vector3d(1.2 - 0.02, -0.014, -0.6 + 0.092), 1e-12));
  }
  SECTION("depth pixels of known Velodyne points") {
    const std::vector<Eigen::Vector3d> points = fx::ScanPoints();
    // (10, 1, 0.5): cam = R X + T = (-1, -0.6, 9.8); rect (0.6, -1, 9.8); u = 50 * 0.6 / 9.8 + 20
    // = 23.06, v = -50 / 9.8 + 15 = 9.90: pixel (23, 10), 9.8 * 256 = 2508.8 -> 2509.
    // (20, 2, 1) lands on the same pixel at 19.8 m: the nearer is kept. The others are behind
    // the camera or outside the image.
    const StereoRig grey = kitti::RectifiedRig(cal, kitti::Pair::kGrey);
    const std::vector<uint16_t> depth =
        kitti::DepthImage(points, kitti::LeftFromVelo(cal, kitti::Pair::kGrey), grey.left);
    REQUIRE(depth.size() == static_cast<size_t>(fx::kWidth * fx::kHeight));
    CHECK(depth[10 * fx::kWidth + 23] == 2509);
    CHECK(std::count_if(depth.begin(), depth.end(), [](uint16_t d) { return d != 0; }) == 1);
    // Colour, with P_rect_02 directly: P (0.6, -1, 9.8, 1) = (231, 98, 9.82): pixel (23.52 ->
    // 24, 9.98 -> 10), 9.82 * 256 = 2513.9 -> 2514.
    const StereoRig colour = kitti::RectifiedRig(cal, kitti::Pair::kColour);
    const std::vector<uint16_t> depth2 =
        kitti::DepthImage(points, kitti::LeftFromVelo(cal, kitti::Pair::kColour), colour.left);
    CHECK(depth2[10 * fx::kWidth + 24] == 2514);
  }
}

TEST_CASE("Bad KITTI files: errors name the file and the problem", "[kitti]") {
  TempDir tmp("kitti-bad");
  const std::string drive = fx::WriteDrive(tmp.path());
  SECTION("calibration") {
    test::WriteFile(tmp / "calib_velo_to_cam.txt", "R: 1 0 0 0 1 0 0 0 1\n");
    const std::string msg = test::InputErrorOf([&] { kitti::ReadCalibration(tmp.path()); });
    CHECK(msg.find("calib_velo_to_cam.txt") != std::string::npos);
    CHECK(msg.find("'T'") != std::string::npos);
    test::WriteFile(tmp / "calib_velo_to_cam.txt", "R: 1 0 0 0 2 0 0 0 1\nT: 0 0 0\n");
    CHECK(test::InputErrorOf([&] { kitti::ReadCalibration(tmp.path()); }).find("not a rotation") !=
          std::string::npos);
    std::filesystem::remove(tmp / "calib_cam_to_cam.txt");
    CHECK(test::InputErrorOf([&] {
            kitti::FindCalibrationDir(drive);
          }).find("calib_cam_to_cam.txt") != std::string::npos);
  }
  SECTION("OXTS packets") {
    const std::string packet = drive + "/oxts/data/" + fx::FrameName(1, "txt");
    test::WriteFile(packet, "49.0 8.4 nan 0 0 0\n");
    std::string msg = test::InputErrorOf([&] { kitti::ReadOxtsPacket(packet); });
    CHECK(msg.find(packet) != std::string::npos);
    CHECK(msg.find("alt") != std::string::npos);
    test::WriteFile(packet, "49.0 8.4 110\n");
    CHECK(test::InputErrorOf([&] { kitti::ReadOxtsPacket(packet); }).find("3 values") !=
          std::string::npos);
  }
  SECTION("Velodyne scan of a partial point") {
    const std::string scan = drive + "/velodyne_points/data/" + fx::FrameName(0, "bin");
    test::WriteFile(scan, std::string(20, '\0'));
    CHECK(test::InputErrorOf([&] { kitti::ReadVelodyneScan(scan); }).find(scan) !=
          std::string::npos);
  }
  SECTION("Velodyne text scan") {
    const std::string scan = drive + "/velodyne_points/data/" + fx::FrameName(0, "txt");
    test::WriteFile(scan, "1 2 3 0.5\n\n4 5 6 0.25\r\n");
    const std::vector<Eigen::Vector3d> points = kitti::ReadVelodyneFile(scan);
    REQUIRE(points.size() == 2);
    CHECK(points[1] == Eigen::Vector3d(4, 5, 6));
    test::WriteFile(scan, "1 2 3 0.5\n4 nan 6 0.25\n");
    CHECK(test::InputErrorOf([&] { kitti::ReadVelodyneFile(scan); }).find(scan + ":2") !=
          std::string::npos);
    test::WriteFile(scan, "1 2 3\n");
    CHECK(test::InputErrorOf([&] { kitti::ReadVelodyneFile(scan); }).find("x y z reflectance") !=
          std::string::npos);
    test::WriteFile(scan, "1 2 3 4 5\n");
    CHECK(test::InputErrorOf([&] { kitti::ReadVelodyneFile(scan); }).find(scan + ":1") !=
          std::string::npos);
    CHECK(test::InputErrorOf([&] {
            kitti::ReadVelodyneFile(drive + "/scan.pcd");
          }).find(".bin (float32) or .txt") != std::string::npos);
  }
}

TEST_CASE("lidar0 depth maps: the writer, the scan list and LoadLidarDepth", "[kitti][session]") {
  TempDir tmp("lidar0");
  SessionInfo info;
  info.width = 8;
  info.height = 6;
  SessionWriter w(tmp / "s", info, false);
  const cv::Mat image(6, 8, CV_8UC1, cv::Scalar(1));
  cv::Mat depth(6, 8, CV_16UC1, cv::Scalar(0));
  depth.at<uint16_t>(2, 3) = 2509;  // 9.80078125 m
  LidarInfo lidar;
  lidar.sensor = "test";
  for (int k = 0; k < 2; ++k) {
    cv::imwrite(w.AddImage(0, 100 + k), image);
    cv::imwrite(w.AddImage(1, 100 + k), image);
    cv::imwrite(w.AddLidarDepth(100 + k, lidar), depth);
  }
  w.Finish();
  const Session s = Session::Open(tmp / "s");
  REQUIRE(s.HasLidar());
  CHECK(s.LoadLidar().frame == "cam0");
  const std::vector<LidarScan> scans = s.LidarScans();
  REQUIRE(scans.size() == 2);
  CHECK(scans[1].timestamp_ns == 101);
  const cv::Mat m = Session::LoadLidarDepth(scans[0].path);
  CHECK(m.type() == CV_32FC1);
  CHECK(m.at<float>(2, 3) == 2509.0f / 256.0f);
  CHECK(m.at<float>(0, 0) == 0.0f);
  const SessionInspection r = InspectSession(tmp / "s");
  REQUIRE(r.lidar);
  CHECK(r.lidar->scans == 2);
  CHECK(r.lidar->scans_at_frames == 2);

  // An 8-bit image, a missing file, a bad lidar.yaml: errors naming the file.
  cv::imwrite(scans[1].path, image);
  CHECK(test::InputErrorOf([&] { Session::LoadLidarDepth(scans[1].path); }).find("16-bit") !=
        std::string::npos);
  CHECK(test::InputErrorOf([&] { Session::LoadLidarDepth(tmp / "none.png"); }).find("none.png") !=
        std::string::npos);
  test::WriteFile(tmp / "s/lidar0/lidar.yaml",
                  "format: stereocal-lidar-depth/1\nframe: cam0\ndepth_scale: 1000\n");
  CHECK(test::InputErrorOf([&] { s.LoadLidar(); }).find("depth_scale") != std::string::npos);
  test::WriteFile(tmp / "s/lidar0/lidar.yaml",
                  "format: stereocal-lidar-depth/1\nframe: cam7\ndepth_scale: 256\n");
  CHECK(test::InputErrorOf([&] { s.LoadLidar(); }).find("cam7") != std::string::npos);
}
