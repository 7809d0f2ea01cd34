// A small KITTI raw drive in the "extract" layout (raw images, 100-Hz OXTS packets with gaps, text
// Velodyne scans, no OXTS or Velodyne timestamps), written by the tests next to the sync fixture
// of kitti_fixture.h, whose times, OXTS track, scan points and Velodyne / IMU calibration it
// shares. The raw images are made by the inverse of the rectification: every raw pixel is
// undistorted and turned into the rectified image with cv::undistortPoints and takes the value of
// a known smooth pattern there, so the imported (rectified) images must show that pattern.
#pragma once

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <string>
#include <vector>

#include "tests/core/kitti_fixture.h"

namespace stereocal::test::kitti_extract_fixture {

namespace fx = stereocal::test::kitti_fixture;

constexpr int kRawWidth = 48, kRawHeight = 36;
constexpr int kFrames = 5;
constexpr int kMissingRightFrame = 3;  // image_01 has no file for this frame
// The packets present (100-Hz index), with gaps like a partial extract copy.
inline std::vector<int> PacketIndices() { return {0, 2, 5, 9, 14, 20, 26, 33, 40, 47}; }
// The scans present (10-Hz index), one of them on the frame without a right image.
inline std::vector<int> ScanIndices() { return {1, 3, 4}; }

// Raw camera N (0: left, 1: right): K, D (k1 k2 p1 p2 k3), R_rect_0N (rectified from raw), and
// the rectified K of P_rect_0N (the sync fixture's f = 50, principal point (20, 15)).
struct RawCamera {
  cv::Matx33d k, r_rect, k_rect;
  cv::Vec<double, 5> d;
};
inline RawCamera Camera(int n) {
  const double a = n == 0 ? 0.0 : -0.02, b = n == 0 ? 0.0 : 0.01;  // about y, then x
  const cv::Matx33d ry(std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a));
  const cv::Matx33d rx(1, 0, 0, 0, std::cos(b), -std::sin(b), 0, std::sin(b), std::cos(b));
  RawCamera c;
  c.k = n == 0 ? cv::Matx33d(55, 0, 24, 0, 54, 18, 0, 0, 1)
               : cv::Matx33d(56, 0, 23.5, 0, 55, 18.5, 0, 0, 1);
  c.d = n == 0 ? cv::Vec<double, 5>(-0.2, 0.05, 0.001, -0.001, 0)
               : cv::Vec<double, 5>(-0.15, 0.03, -0.001, 0.0005, 0.01);
  c.r_rect = rx * ry;
  c.k_rect = cv::Matx33d(50, 0, 20, 0, 50, 15, 0, 0, 1);
  return c;
}

// The rectified scene of frame k at rectified pixel (u, v): smooth, so bilinear interpolation
// reproduces it to a fraction of a grey level.
inline double Pattern(double u, double v, int k) {
  return 128 + 60 * std::sin((u + k) / 3.0) * std::cos(v / 4.0);
}

inline std::string Numbers(const double* v, int count) {
  std::string s;
  char buf[32];
  for (int i = 0; i < count; ++i) {
    std::snprintf(buf, sizeof(buf), "%s%.12g", i ? " " : "", v[i]);
    s += buf;
  }
  return s;
}

// calib_cam_to_cam.txt with the raw keys of cameras 0 and 1 and the sync fixture's P_rect
// (R_rect_00 = I here, so the sync fixture's Velodyne points land on hand-computable pixels).
inline std::string CamToCam() {
  std::string s = "calib_time: 09-Jan-2012 13:57:47\nS_rect_00: 4.000000e+01 3.000000e+01\n";
  for (int n = 0; n < 2; ++n) {
    const RawCamera c = Camera(n);
    const std::string id = "0" + std::to_string(n);
    s += "S_" + id + ": 48 36\nK_" + id + ": " + Numbers(c.k.val, 9) + "\nD_" + id + ": " +
         Numbers(c.d.val, 5) + "\nR_rect_" + id + ": " + Numbers(c.r_rect.val, 9) + "\n";
  }
  return s +
         "P_rect_00: 50 0 20 0 0 50 15 0 0 0 1 0\n"
         "P_rect_01: 50 0 20 -25 0 50 15 0 0 0 1 0\n"
         "P_rect_02: 50 0 20 5 0 50 15 1 0 0 1 0.02\n"
         "P_rect_03: 50 0 20 -20 0 50 15 0 0 0 1 0\n";
}

// Raw image of camera n at frame k: each raw pixel takes the pattern at its rectified position.
inline cv::Mat RawImage(int n, int k) {
  const RawCamera c = Camera(n);
  std::vector<cv::Point2f> raw, rect;
  for (int y = 0; y < kRawHeight; ++y)
    for (int x = 0; x < kRawWidth; ++x) raw.emplace_back(x, y);
  cv::undistortPoints(raw, rect, c.k, c.d, c.r_rect, c.k_rect);
  cv::Mat image(kRawHeight, kRawWidth, CV_8UC1);
  for (size_t i = 0; i < raw.size(); ++i) {
    image.at<uint8_t>(static_cast<int>(raw[i].y), static_cast<int>(raw[i].x)) =
        cv::saturate_cast<uint8_t>(Pattern(rect[i].x, rect[i].y, k));
  }
  return image;
}

inline void WriteTextScan(const std::string& path) {
  std::string text;
  char buf[128];
  for (const Eigen::Vector3d& p : fx::ScanPoints()) {
    std::snprintf(buf, sizeof(buf), "%.3f %.3f %.3f 0.25\n", p.x(), p.y(), p.z());
    text += buf;
  }
  WriteFile(path, text);
}

// Writes the drive under `date_dir` and returns the drive folder.
inline std::string WriteDrive(const std::string& date_dir) {
  WriteFile(date_dir + "/calib_cam_to_cam.txt", CamToCam());
  WriteFile(date_dir + "/calib_velo_to_cam.txt", fx::VeloToCam());
  WriteFile(date_dir + "/calib_imu_to_velo.txt", fx::ImuToVelo());
  const std::string drive = date_dir + "/2011_09_26_drive_0002_extract";
  for (int n = 0; n < 2; ++n) {
    const std::string folder = drive + "/image_0" + std::to_string(n);
    std::filesystem::create_directories(folder + "/data");
    std::string times;
    for (int k = 0; k < kFrames; ++k) {
      times += fx::TimeText(k, n == 0 ? 0 : 3000) + "\n";
      if (n == 1 && k == kMissingRightFrame) continue;
      cv::imwrite(folder + "/data/" + fx::FrameName(k, "png"), RawImage(n, k));
    }
    WriteFile(folder + "/timestamps.txt", times);
  }
  for (int i : PacketIndices())
    WriteFile(drive + "/oxts/data/" + fx::FrameName(i, "txt"), fx::OxtsLineAt(0.01 * i));
  for (int i : ScanIndices())
    WriteTextScan(drive + "/velodyne_points/data/" + fx::FrameName(i, "txt"));
  return drive;
}

}  // namespace stereocal::test::kitti_extract_fixture
