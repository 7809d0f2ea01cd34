// Stereo against sparse LiDAR depth (eval/depth_lidar.h): the ratio fit on synthetic points with a
// known scale and disparity offset, the metrics against hand-computed values, the mapping of LiDAR
// pixels into a rectified frame against OpenCV, and `stereocal eval` on a tiny simulated session
// whose truth depth, sampled sparsely, serves as LiDAR.
#include "eval/depth_lidar.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>
#include <tuple>

#include "core/calibration_io.h"
#include "core/pfm.h"
#include "core/rectify.h"
#include "core/session.h"
#include "eval/evaluate.h"
#include "tests/eval/synthetic_session.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::eval;

namespace {

constexpr double kRadPerDeg = M_PI / 180.0;

// Points 5-60 m in columns +-600 px from the centre, nearer ones farther out (as on a road):
// stereo disparity s (d + delta g) + noise, d = f B / Z, g = 1 + (x / f)^2.
void SyntheticRatios(double s, double delta_px, double f_px, double baseline_m,
                     std::vector<double>* ranges, std::vector<double>* ratios,
                     std::vector<double>* gains) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> range(5, 60), side(-1, 1);
  std::normal_distribution<double> noise(0, 0.2);
  for (int i = 0; i < 40000; ++i) {
    const double z = range(rng), d = f_px * baseline_m / z;
    const double x = 600 * side(rng) * 5 / z, g = 1 + (x / f_px) * (x / f_px);
    const double d_stereo = s * (d + delta_px * g) + noise(rng);
    ranges->push_back(z);
    ratios->push_back(z / (f_px * baseline_m / d_stereo));
    gains->push_back(g);
  }
}

}  // namespace

TEST_CASE("lidar ratio fit recovers a known depth scale and disparity offset",
          "[unit][eval][lidar]") {
  const double f = 721.5, b = 0.537;
  const LidarDepthOptions o;
  // s, delta and which one the diagnosis names: at 25 m, d = 15.5 px, delta 0.15 px is 0.97 %.
  const std::tuple<double, double, const char*> cases[] = {{1.006, 0.15, "changes with range"},
                                                           {1.0, -0.6, "changes with range"},
                                                           {0.98, 0.0, "constant ratio"}};
  for (const auto& [s, delta, dominant] : cases) {
    std::vector<double> z, r, g;
    SyntheticRatios(s, delta, f, b, &z, &r, &g);
    const LidarRatioFit fit = FitLidarRatio(BinLidarRatios(z, r, g, o.bin_edges_m), f, b, o);
    INFO("s " << s << " delta " << delta);
    REQUIRE(fit.ok);
    CHECK(fit.bins == 12);  // 2.5 m bins from 10 to 40 m
    CHECK(fit.s == Approx(s).margin(5e-4));
    CHECK(fit.delta_px == Approx(delta).margin(0.02));
    CHECK(fit.depth_scale_error_pct == Approx(100 * (fit.s - 1)));
    CHECK(fit.yaw_error_deg == Approx(-fit.delta_px / f / kRadPerDeg));
    CHECK(fit.diagnosis.find(dominant) != std::string::npos);
  }
  // Too few bins inside the fit range: no fit, and it says why.
  std::vector<double> z = {12, 13, 14}, r = {1, 1, 1}, g = {1, 1, 1};
  const LidarRatioFit none = FitLidarRatio(BinLidarRatios(z, r, g, o.bin_edges_m), f, b, o);
  CHECK_FALSE(none.ok);
  CHECK(none.note.find("fewer than 3") != std::string::npos);
}

TEST_CASE("lidar metrics: D1, bad-N and average error by hand", "[unit][eval][lidar]") {
  Rectification rect;
  rect.width = 5;
  rect.height = 1;
  rect.f_px = 100;
  rect.baseline_m = 1;  // d = 100 / Z
  RectifiedLidar lidar;
  lidar.gt_disparity = (cv::Mat_<float>(1, 5) << 10, 50, 100, 20, 30);
  lidar.depth_m = (cv::Mat_<float>(1, 5) << 10, 2, 1, 5, 100.0f / 30);
  lidar.points = 5;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // errors 0.5, 2.6, 4 (4 % of 100: not D1), 4 (20 % of 20: D1), no estimate
  const cv::Mat disparity = (cv::Mat_<float>(1, 5) << 10.5f, 52.6f, 104, 24, nan);
  LidarDepthAccumulator acc;
  acc.Add(disparity, lidar, rect);
  const LidarDepthResult r = acc.Finish(rect);
  CHECK(r.points == 5);
  CHECK(r.disparity.gt_pixels == 5);
  CHECK(r.disparity.bad1_pct == Approx(80));
  CHECK(r.disparity.bad2_pct == Approx(80));
  CHECK(r.disparity.bad3_pct == Approx(60));
  CHECK(r.disparity.d1_pct == Approx(40));
  CHECK(r.disparity.avgerr_px == Approx((0.5 + 2.6 + 4 + 4) / 4).epsilon(1e-5));
  CHECK(r.disparity.density_pct == Approx(80));
  // Z_lidar / Z_stereo = d_stereo / d_lidar.
  REQUIRE(acc.ratios().size() == 4);
  CHECK(acc.ratios()[1] == Approx(52.6 / 50).epsilon(1e-5));
  CHECK(acc.ranges_m()[1] == Approx(2));
  // Column 1 of a rectification with cx 0 and f 100: g = 1 + (1 / 100)^2.
  CHECK(acc.yaw_gains()[1] == Approx(1.0001));
}

TEST_CASE("lidar pixels map into the rectified frame as OpenCV's undistortPoints says",
          "[unit][eval][lidar]") {
  const StereoRig rig = test::SyntheticTruthRig();
  const Rectification rect = StereoRectify(rig);
  cv::Mat K1, D1, K2, D2, R1, R2, P1, P2;
  cv::eigen2cv(rig.left.K(), K1);
  cv::eigen2cv(rig.right.K(), K2);
  D1 = cv::Mat(rig.left.Distortion()).clone();
  D2 = cv::Mat(rig.right.Distortion()).clone();
  cv::eigen2cv(rect.R1, R1);
  cv::eigen2cv(rect.R2, R2);
  cv::eigen2cv(rect.P1, P1);
  cv::eigen2cv(rect.P2, P2);
  cv::Mat depth = cv::Mat::zeros(rig.left.height, rig.left.width, CV_32F);
  const std::vector<cv::Point2f> pixels = {{40, 30}, {161, 119}, {290, 210}, {100, 200}};
  const std::vector<float> z = {3.5f, 8.0f, 20.0f, 5.5f};
  for (size_t i = 0; i < pixels.size(); ++i) depth.at<float>(cv::Point(pixels[i])) = z[i];
  const RectifiedLidar mapped = MapLidarToRectified(depth, rig.left, rect);
  CHECK(mapped.points == 4);
  std::vector<cv::Point2f> left_rect, normalised;
  cv::undistortPoints(pixels, left_rect, K1, D1, R1, P1);
  cv::undistortPoints(pixels, normalised, K1, D1);
  cv::Mat right_from_left_rotation, rvec;
  cv::eigen2cv(Eigen::Matrix3d(rig.right_from_left.RotationMatrix()), right_from_left_rotation);
  cv::Rodrigues(right_from_left_rotation, rvec);
  const cv::Vec3d tvec(rig.right_from_left.translation.data());
  for (size_t i = 0; i < pixels.size(); ++i) {
    // The point seen by the right camera (OpenCV's projection), rectified by OpenCV.
    const cv::Point3d x(normalised[i].x * z[i], normalised[i].y * z[i], z[i]);
    std::vector<cv::Point2d> right;
    cv::projectPoints(std::vector<cv::Point3d>{x}, rvec, tvec, K2, D2, right);
    std::vector<cv::Point2f> right_rect;
    cv::undistortPoints(std::vector<cv::Point2f>{right[0]}, right_rect, K2, D2, R2, P2);
    const cv::Point at(static_cast<int>(std::lround(left_rect[i].x)),
                       static_cast<int>(std::lround(left_rect[i].y)));
    INFO("pixel " << pixels[i] << " -> rectified " << left_rect[i]);
    REQUIRE(std::isfinite(mapped.gt_disparity.at<float>(at)));
    CHECK(right_rect[0].y == Approx(left_rect[i].y).margin(1e-2));
    CHECK(mapped.gt_disparity.at<float>(at) ==
          Approx(left_rect[i].x - right_rect[0].x).margin(1e-2));
  }
}

TEST_CASE("eval with lidar0: the truth calibration fits s = 1, a yaw or baseline error shows",
          "[unit][eval][lidar]") {
  test::TempDir dir("lidar-eval");
  const std::string session = dir / "session";
  // Six frames: the plane 4.0 to 7.5 m away, a range wide enough to tell s from delta.
  test::WriteSyntheticSession(session, {6, false, 320, 240, std::nullopt});
  test::AddLidarFromTruth(session, 4);
  const StereoRig truth = test::SyntheticTruthRig();
  WriteCalDir(dir / "yaw", test::Miscalibrated(truth, 0.5, 1.0), false);
  WriteCalDir(dir / "baseline", test::Miscalibrated(truth, 0.0, 1.02), false);
  EvalOptions o;
  o.session = session;
  o.out = dir / "eval";
  o.calibrations = {{"yaw", dir / "yaw"}, {"baseline", dir / "baseline"}};
  o.sgbm.num_disparities = 64;
  // The plane lies 3.5-9.5 m away: bins and fit range there.
  o.lidar.bin_edges_m.clear();
  for (double e = 3.0; e <= 10.0; e += 0.5) o.lidar.bin_edges_m.push_back(e);
  o.lidar.fit_min_m = 3.0;
  o.lidar.fit_max_m = 10.0;
  const Summary s = RunEval(o);
  const test::CommandResult valid = test::ValidateJson("summary", o.out + "/summary.json");
  INFO(valid.output);
  CHECK(valid.exit_code == 0);
  const Summary read = ReadSummary(o.out + "/summary.json");
  for (const std::string name : {"truth", "yaw", "baseline"}) {
    INFO(name);
    REQUIRE(read.calibrations.at(name).depth_vs_lidar);
    const LidarSection& l = *read.calibrations.at(name).depth_vs_lidar;
    CHECK(l.frames == 6);
    CHECK(l.points > 15000);
    REQUIRE(l.disparity);
    REQUIRE(l.fit.ok);
  }
  const LidarRatioFit t = read.calibrations.at("truth").depth_vs_lidar->fit;
  const LidarRatioFit y = read.calibrations.at("yaw").depth_vs_lidar->fit;
  const LidarRatioFit b = read.calibrations.at("baseline").depth_vs_lidar->fit;
  CHECK(std::abs(t.depth_scale_error_pct) < 0.3);
  CHECK(std::abs(t.yaw_error_deg) < 0.05);
  // The truth: every point with an estimate within 1 px, but for a few (invalid ones count as bad).
  const DisparityMetrics& truth_d = read.calibrations.at("truth").depth_vs_lidar->disparity->all;
  CHECK(truth_d.avgerr_px < 0.3);
  CHECK(truth_d.bad1_pct - (100 - truth_d.density_pct) < 2);
  // 0.5 deg at f 296 px: disparities off by about 2.6 px.
  CHECK(read.calibrations.at("yaw").depth_vs_lidar->disparity->all.avgerr_px > 2);
  // The yaw calibration is short of the truth by 0.5 deg: yaw error -0.5 deg.
  CHECK(y.yaw_error_deg - t.yaw_error_deg == Approx(-0.5).margin(0.1));
  // Baseline x 1.02: stereo depth 2 % too long, Z_lidar / Z_stereo = 1 / 1.02.
  CHECK(b.depth_scale_error_pct - t.depth_scale_error_pct ==
        Approx(100 * (1 / 1.02 - 1)).margin(0.3));
  CHECK(std::abs(b.yaw_error_deg - t.yaw_error_deg) < 0.05);
  // The report draws the section from this summary (make_report.py under Debian's python3).
  const test::CommandResult report =
      test::Run(std::string(STEREOCAL_PYTHON) + " " + test::SourcePath("report/make_report.py") +
                " --eval " + o.out + " --out " + (dir / "report.html"));
  INFO(report.output);
  REQUIRE(report.exit_code == 0);
  std::ifstream html_file(dir / "report.html");
  const std::string html((std::istreambuf_iterator<char>(html_file)), {});
  CHECK(html.find("<h2>Depth against LiDAR</h2>") != std::string::npos);
}
