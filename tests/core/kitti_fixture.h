// A small KITTI raw drive in KITTI's own layout, written by the tests: DATE/calib_*.txt and
// DATE/DATE_drive_0001_sync/{image_00..03, oxts, velodyne_points}. Tiny 40 x 30 images, an OXTS
// track driving at 10 m/s with heading 0.3 rad north of east, and the same four Velodyne points in
// every scan. The values are chosen so that the expected numbers can be worked out by hand (the
// tests give the working).
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/navigation.h"
#include "tests/test_util.h"

namespace stereocal::test::kitti_fixture {

constexpr int kWidth = 40, kHeight = 30;
constexpr int kFrames = 4;
constexpr double kSpeedMps = 10.0;
constexpr double kRoll = 0.1, kPitch = 0.05, kYawEnu = 0.3;  // OXTS convention
constexpr double kLat0 = 49.0, kLon0 = 8.4, kAlt0 = 110.0;
constexpr double kPosAccuracyM = 0.2;

// P_rect: f = 50, principal point (20, 15); 4th columns: cam1 -25 (baseline 0.5 m), cam2
// (5, 1, 0.02), cam3 (-20, 0, 0). R_rect_00 = Rz(90 deg): (x, y, z) -> (-y, x, z).
// T_velo_to_cam: velodyne x forward / y left / z up -> camera, T = (0, -0.1, -0.2).
// T_imu_to_velo: R = I, T = (-1.0, 0, -0.7) (the IMU 1 m behind and 0.7 m below the Velodyne).
inline std::string CamToCam() {
  return "calib_time: 09-Jan-2012 13:57:47\n"
         "corner_dist: 9.950000e-02\n"
         "S_rect_00: 4.000000e+01 3.000000e+01\n"
         "R_rect_00: 0 -1 0 1 0 0 0 0 1\n"
         "P_rect_00: 50 0 20 0 0 50 15 0 0 0 1 0\n"
         "P_rect_01: 50 0 20 -25 0 50 15 0 0 0 1 0\n"
         "P_rect_02: 50 0 20 5 0 50 15 1 0 0 1 0.02\n"
         "P_rect_03: 50 0 20 -20 0 50 15 0 0 0 1 0\n";
}
inline std::string VeloToCam() {
  return "calib_time: 15-Mar-2012 11:37:16\nR: 0 -1 0 0 0 -1 1 0 0\nT: 0 -0.1 -0.2\n"
         "delta_f: 0 0\ndelta_c: 0 0\n";
}
inline std::string ImuToVelo() {
  return "calib_time: 25-May-2012 16:47:16\nR: 1 0 0 0 1 0 0 0 1\nT: -1.0 0 -0.7\n";
}

// Four points (velodyne frame): one in view, one farther on the same pixel, one behind, one
// outside the image.
inline std::vector<Eigen::Vector3d> ScanPoints() {
  return {{10, 1, 0.5}, {20, 2, 1}, {-5, 0, 0}, {1, 5, 0}};
}

// Frame k's times: the left grey camera at 13:04:32.35 + 0.1 s k local time; the right grey
// camera 3 ms later, the colour cameras 6 ms earlier, OXTS 2 ms earlier, Velodyne 16 ms earlier.
inline std::string TimeText(int k, int offset_us) {
  const long us = 350000 + 100000L * k + offset_us;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "2011-09-26 13:04:%02ld.%06ld000", 32 + us / 1000000,
                us % 1000000);
  return buf;
}

// The OXTS packet t_s after the first frame: position along the heading from (kLat0, kLon0),
// east-north-up velocity and forward velocity, attitude constant.
inline std::string OxtsLineAt(double t_s) {
  const LocalNed frame(kLat0, kLon0, kAlt0);
  const double s = kSpeedMps * t_s;
  const Eigen::Vector3d ned(s * std::sin(kYawEnu), s * std::cos(kYawEnu), 0);
  double lat, lon, alt;
  frame.ToGeodetic(ned, &lat, &lon, &alt);
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "%.12f %.12f %.6f %g %g %g %.9f %.9f %g 0 0 0 0 9.81 0 0 9.81 0 0 0 0 0 0 %g 0.05 "
                "4 10 4 4 0\n",
                lat, lon, alt, kRoll, kPitch, kYawEnu, kSpeedMps * std::sin(kYawEnu),
                kSpeedMps * std::cos(kYawEnu), kSpeedMps, kPosAccuracyM);
  return buf;
}
// The packet of frame k (a sync drive: one per frame).
inline std::string OxtsLine(int k) { return OxtsLineAt(0.1 * k); }

inline void WriteScan(const std::string& path) {
  std::vector<float> data;
  for (const Eigen::Vector3d& p : ScanPoints()) {
    data.insert(data.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                             static_cast<float>(p.z()), 0.5f});
  }
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(data.data()),
             static_cast<std::streamsize>(data.size() * sizeof(float)));
}

inline std::string FrameName(int k, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%010d.%s", k, ext);
  return buf;
}

// Writes the drive under `date_dir` and returns the drive folder.
inline std::string WriteDrive(const std::string& date_dir) {
  WriteFile(date_dir + "/calib_cam_to_cam.txt", CamToCam());
  WriteFile(date_dir + "/calib_velo_to_cam.txt", VeloToCam());
  WriteFile(date_dir + "/calib_imu_to_velo.txt", ImuToVelo());
  const std::string drive = date_dir + "/2011_09_26_drive_0001_sync";
  const int camera_offset_us[4] = {0, 3000, -6000, -6000};
  for (int c = 0; c < 4; ++c) {
    const std::string folder = drive + "/image_0" + std::to_string(c);
    std::filesystem::create_directories(folder + "/data");
    std::string times;
    for (int k = 0; k < kFrames; ++k) {
      times += TimeText(k, camera_offset_us[c]) + "\n";
      const cv::Mat image(kHeight, kWidth, c < 2 ? CV_8UC1 : CV_8UC3, cv::Scalar::all(40 + k));
      cv::imwrite(folder + "/data/" + FrameName(k, "png"), image);
    }
    WriteFile(folder + "/timestamps.txt", times);
  }
  std::string oxts_times, velo_times;
  for (int k = 0; k < kFrames; ++k) {
    oxts_times += TimeText(k, -2000) + "\n";
    velo_times += TimeText(k, -16000) + "\n";
    WriteFile(drive + "/oxts/data/" + FrameName(k, "txt"), OxtsLine(k));
    WriteScan(drive + "/velodyne_points/data/" + FrameName(k, "bin"));
  }
  WriteFile(drive + "/oxts/timestamps.txt", oxts_times);
  WriteFile(drive + "/velodyne_points/timestamps.txt", velo_times);
  return drive;
}

}  // namespace stereocal::test::kitti_fixture
