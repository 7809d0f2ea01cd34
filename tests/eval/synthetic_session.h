// A tiny simulated session for eval tests (until/independently of sim/): a textured slanted plane
// rendered through the true lens models by cv::remap, truth/ with the true models and depth maps;
// truth depth sampled sparsely as lidar0/ and rigs with a known yaw or baseline error (also used
// by the selfcal tests of the LiDAR depth check).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/calibration_io.h"
#include "core/pfm.h"
#include "core/session.h"

namespace stereocal::test {

inline StereoRig SyntheticTruthRig(int w = 320, int h = 240) {
  StereoRig rig;
  rig.left = CameraModel(LensModel::kOpenCV5,
                         {300, 300, 161.3, 118.7, -0.20, 0.08, 0.0004, -0.0003, -0.01}, w, h);
  rig.right = CameraModel(LensModel::kOpenCV5,
                          {302, 301.5, 158.9, 121.2, -0.18, 0.06, -0.0002, 0.0005, -0.005}, w, h);
  // Right camera 0.5 m to the right (x_right = x_left - 0.5), toed in by 1 degree.
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(-1.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(0.2 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  rig.right_from_left = Rigid3(R, R * Eigen::Vector3d(-0.5, 0.01, 0.0));
  return rig;
}

// Plane z = z0 + slope * x in the left camera frame; texture: multi-scale noise over the plane.
inline void RenderPlane(const CameraModel& cam, const Rigid3& left_from_cam, double z0,
                        double slope, const cv::Mat& texture, double tex_px_per_m, cv::Mat* image,
                        cv::Mat* depth_left) {
  cv::Mat mx(cam.height, cam.width, CV_32F), my(cam.height, cam.width, CV_32F);
  if (depth_left) depth_left->create(cam.height, cam.width, CV_32F);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      Eigen::Vector3d ray;
      cam.Unproject(Eigen::Vector2d(u, v), &ray);
      const Eigen::Vector3d o = left_from_cam.translation, d = left_from_cam.rotation * ray;
      const double t = (z0 + slope * o.x() - o.z()) / (d.z() - slope * d.x());
      const Eigen::Vector3d p = o + t * d;
      mx.at<float>(v, u) = static_cast<float>(texture.cols / 2 + p.x() * tex_px_per_m);
      my.at<float>(v, u) = static_cast<float>(texture.rows / 2 + p.y() * tex_px_per_m);
      if (depth_left) depth_left->at<float>(v, u) = static_cast<float>(p.z());
    }
  }
  cv::remap(texture, *image, mx, my, cv::INTER_CUBIC, cv::BORDER_REFLECT);
}

inline cv::Mat NoiseTexture(int size, unsigned seed, double scale = 1.0) {
  cv::RNG rng(seed);
  cv::Mat acc = cv::Mat::zeros(size, size, CV_32F);
  for (double sigma : {1.0, 2.5, 6.0, 15.0}) {
    cv::Mat n(size, size, CV_32F);
    rng.fill(n, cv::RNG::NORMAL, 0, 1);
    cv::GaussianBlur(n, n, cv::Size(0, 0), sigma * scale);
    cv::normalize(n, n, -1, 1, cv::NORM_MINMAX);
    acc += n;
  }
  cv::Mat out;
  cv::normalize(acc, acc, 20, 235, cv::NORM_MINMAX);
  acc.convertTo(out, CV_8U);
  return out;
}

struct SyntheticOptions {
  int frames = 3;
  bool with_nav = true;  // nav0 without targets (depth section must say so)
  int width = 320, height = 240;
  std::optional<StereoRig> rig;  // default: SyntheticTruthRig(width, height)
};

inline void WriteSyntheticSession(const std::string& dir, const SyntheticOptions& o = {}) {
  const StereoRig rig = o.rig ? *o.rig : SyntheticTruthRig(o.width, o.height);
  SessionInfo info;
  info.width = o.width;
  info.height = o.height;
  info.source = "eval test (cv::remap of a texture)";
  info.baseline_m = rig.Baseline();
  info.body_from_cam0 = Rigid3();
  SessionWriter writer(dir, info, true);
  const cv::Mat texture = NoiseTexture(2048, 7);
  const std::string truth = writer.TruthDir();
  std::filesystem::create_directories(truth + "/depth/cam0");
  WriteMrcalCameraModel(truth + "/left.cameramodel", rig.left, Rigid3(), true);
  WriteMrcalCameraModel(truth + "/right.cameramodel", rig.right, rig.right_from_left, true);
  const Rigid3 left_from_right = rig.right_from_left.Inverse();
  std::vector<NavSample> nav;
  for (int i = 0; i < o.frames; ++i) {
    const int64_t t = 1'700'000'000'000'000'000LL + i * 200'000'000LL;
    cv::Mat l, r, depth;
    const double z0 = 4.0 + 0.7 * i;
    RenderPlane(rig.left, Rigid3(), z0, 0.25, texture, 220.0, &l, &depth);
    RenderPlane(rig.right, left_from_right, z0, 0.25, texture, 220.0, &r, nullptr);
    cv::imwrite(writer.AddImage(0, t), l);
    cv::imwrite(writer.AddImage(1, t), r);
    std::vector<float> dv(depth.begin<float>(), depth.end<float>());
    WritePfm(truth + "/depth/cam0/" + std::to_string(t) + ".pfm", o.width, o.height, dv);
  }
  if (o.with_nav) {
    for (int i = 0; i < 2 * o.frames + 2; ++i) {
      NavSample s;
      s.t_ns = 1'700'000'000'000'000'000LL - 200'000'000LL + i * 200'000'000LL;
      s.lat_deg = 63.43;
      s.lon_deg = 10.39;
      s.std_north = s.std_east = 0.4;
      s.std_down = 0.8;
      nav.push_back(s);
    }
    writer.WriteNav(nav);
  }
  writer.Finish();
}

// The truth rig perturbed as a remounted rig would be: relative yaw +0.05 deg, fx +0.3 %.
inline Calibration PerturbedCalibration(const StereoRig& truth) {
  Calibration c;
  c.rig = truth;
  c.rig.right.intrinsics[0] *= 1.003;
  const Eigen::Matrix3d dR =
      Eigen::AngleAxisd(0.05 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.rig.right_from_left =
      Rigid3(dR * truth.right_from_left.RotationMatrix(), truth.right_from_left.translation);
  c.info = {{"method", "test-perturbed"}};
  return c;
}

// truth/depth/cam0 of a session sampled on a sparse grid as lidar0/ (KITTI's depth PNG).
inline void AddLidarFromTruth(const std::string& dir, int step) {
  const Session session = Session::Open(dir);
  std::filesystem::create_directories(dir + "/lidar0/data");
  std::ofstream csv(dir + "/lidar0/data.csv");
  csv << "#timestamp [ns],filename\n";
  int frame = 0;
  for (const ImageFrame& f : session.frames(0)) {
    int w = 0, h = 0;
    const std::vector<float> z =
        ReadPfm(session.TruthDir() + "/depth/cam0/" + std::to_string(f.t_ns) + ".pfm", &w, &h);
    cv::Mat png = cv::Mat::zeros(h, w, CV_16U);
    // A grid shifted from frame to frame, as scans do.
    for (int v = frame++ % step; v < h; v += step)
      for (int u = v % step; u < w; u += step)
        png.at<uint16_t>(v, u) = static_cast<uint16_t>(std::lround(z[v * w + u] * 256.0));
    const std::string name = std::to_string(f.t_ns) + ".png";
    if (!cv::imwrite(dir + "/lidar0/data/" + name, png))
      throw std::runtime_error("cannot write " + dir + "/lidar0/data/" + name);
    csv << f.t_ns << "," << name << "\n";
  }
}

// The rig as calibrated with its right camera's relative yaw short by `yaw_deg` and its baseline
// times `baseline_scale`.
inline Calibration Miscalibrated(const StereoRig& truth, double yaw_deg, double baseline_scale) {
  Calibration c;
  c.rig = truth;
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // left_from_right' = left_from_right Ry(-yaw): right_from_left' = Ry(yaw) right_from_left.
  c.rig.right_from_left =
      Rigid3(Eigen::Matrix3d(turn * truth.right_from_left.RotationMatrix()),
             Eigen::Vector3d(turn * truth.right_from_left.translation * baseline_scale));
  return c;
}

}  // namespace stereocal::test
