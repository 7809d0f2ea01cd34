// Unit tests of eval/: projection difference on analytic cases, sub-pixel refinement on a known
// shift, disparity metrics on hand-counted maps, ground-truth disparity on a plane, target depth
// against a hull placed analytically.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/calibration_json.h"
#include "core/error.h"
#include "eval/compare.h"
#include "eval/depth_gnss.h"
#include "eval/disparity.h"
#include "eval/evaluate.h"
#include "eval/projection_diff.h"
#include "eval/rectification.h"
#include "tests/eval/synthetic_session.h"

using namespace stereocal;
using namespace stereocal::eval;

TEST_CASE("projection diff of a model with itself is zero", "[eval][projdiff]") {
  const CameraModel m = test::SyntheticTruthRig().left;
  const ProjectionDiffResult r = ProjectionDiff(m, m);
  CHECK(r.grid_width == 60);
  CHECK(r.grid_height == 45);  // round(240 / 320 * 60), as mrcal.sample_imager
  CHECK(r.valid == 60 * 45);
  CHECK(r.max_px < 1e-6);
}

TEST_CASE("projection diff of a focal-length change equals the analytic radial scaling",
          "[eval][projdiff]") {
  // Pinhole, same principal point, fx' = 1.01 fx, fy' = fy: by symmetry the fitted rotation is the
  // identity to first order and |dq| = 0.01 |u - cx|.
  const CameraModel a(LensModel::kPinhole, {400, 400, 159.5, 119.5}, 320, 240);
  const CameraModel b(LensModel::kPinhole, {404, 400, 159.5, 119.5}, 320, 240);
  ProjectionDiffOptions o;
  o.grid_width = 33;
  o.grid_height = 25;
  const ProjectionDiffResult r = ProjectionDiff(a, b, o);
  std::vector<double> expected;
  for (int j = 0; j < 25; ++j)
    for (int i = 0; i < 33; ++i) expected.push_back(0.01 * std::abs(319.0 * i / 32 - 159.5));
  CHECK(r.median_px == Approx(Percentile(expected, 50)).margin(2e-3));
  CHECK(r.max_px == Approx(0.01 * 159.5).margin(5e-3));
}

TEST_CASE("projection diff absorbs most of a principal-point shift as a rotation",
          "[eval][projdiff]") {
  // A cx shift of f tan(0.3 deg) = 2.09 px is, to first order, a 0.3 degree yaw of the camera
  // frame: the fit finds that rotation and leaves only the second-order part (about
  // 2.09 px * tan^2(field angle), up to 0.33 px at the left/right edges).
  const CameraModel a(LensModel::kPinhole, {400, 400, 159.5, 119.5}, 320, 240);
  CameraModel b = a;
  b.intrinsics[2] += 400 * std::tan(0.3 * M_PI / 180);
  const ProjectionDiffResult r = ProjectionDiff(a, b);
  CHECK(r.median_px < 0.15);
  CHECK(r.max_px < 0.5);
  const double angle = Eigen::AngleAxisd(r.b_from_a).angle() * 180 / M_PI;
  CHECK(angle == Approx(0.3).epsilon(0.1));
}

TEST_CASE("projection diff rejects different image sizes", "[eval][projdiff]") {
  const CameraModel a(LensModel::kPinhole, {400, 400, 159.5, 119.5}, 320, 240);
  const CameraModel b(LensModel::kPinhole, {400, 400, 159.5, 119.5}, 640, 480);
  CHECK_THROWS_AS(ProjectionDiff(a, b), InputError);
}

TEST_CASE("Percentile interpolates like numpy", "[eval]") {
  CHECK(Percentile({1, 2, 3, 4}, 50) == Approx(2.5));
  CHECK(Percentile({1, 2, 3, 4}, 95) == Approx(3.85));
  CHECK(std::isnan(Percentile({}, 50)));
}

namespace {

// A pair shifted by an exact sub-pixel amount: both images are box-filtered (INTER_AREA)
// 8:1 reductions of one high-resolution texture, the right one cut 8 * shift high-resolution
// pixels further (integer), so right(q) = left(q + shift) exactly, without interpolation.
void ShiftedPair(int width, int height, int dx8, int dy8, cv::Mat* left, cv::Mat* right) {
  // Texture with detail down to ~2 px (a camera's blur), made at the low resolution and
  // upsampled, so the reduction does not alias.
  cv::Mat hi;
  cv::resize(test::NoiseTexture(std::max(width, height) + 40, 11, 2.0), hi, cv::Size(), 8, 8,
             cv::INTER_CUBIC);
  const int m = 8 * 20;
  cv::resize(hi(cv::Rect(m, m, 8 * width, 8 * height)), *left, cv::Size(width, height), 0, 0,
             cv::INTER_AREA);
  cv::resize(hi(cv::Rect(m + dx8, m + dy8, 8 * width, 8 * height)), *right, cv::Size(width, height),
             0, 0, cv::INTER_AREA);
}

}  // namespace

TEST_CASE("sub-pixel refinement recovers a known sub-pixel shift", "[eval][rect]") {
  // right(q) = left(q + (dx8, dy8) / 8): a left point p matches p - (dx, dy) in the right image.
  cv::Mat left, right;
  ShiftedPair(300, 300, 59, 3, &left, &right);  // 7.375 px, 0.375 px
  const double dx = 59 / 8.0, dy = 3 / 8.0;
  int n = 0;
  double max_err = 0, sum_ex = 0, sum_ey = 0;
  for (int y = 40; y < 260; y += 30) {
    for (int x = 40; x < 260; x += 30) {
      // Fractional left points (as SIFT gives) and an initial guess ~0.5 px off.
      const cv::Point2f pl(static_cast<float>(x + 0.3), static_cast<float>(y + 0.6));
      cv::Point2f pr(static_cast<float>(x - 7), static_cast<float>(y));
      REQUIRE(RefineMatch(left, right, pl, &pr, 21, 2.0));
      const double ex = pl.x - pr.x - dx, ey = pl.y - pr.y - dy;
      max_err = std::max({max_err, std::abs(ex), std::abs(ey)});
      sum_ex += ex;
      sum_ey += ey;
      ++n;
    }
  }
  CHECK(n == 64);
  CHECK(std::abs(sum_ex / n) < 0.01);  // bias
  CHECK(std::abs(sum_ey / n) < 0.01);
  CHECK(max_err < 0.03);  // every point
}

TEST_CASE("rectification quality meter measures a known vertical shift", "[eval][rect]") {
  cv::Mat left, right;
  ShiftedPair(480, 400, 96, -5, &left, &right);  // disparity 12 px, dy = -0.625 px
  RectificationQualityMeter meter;
  meter.Add(left, right);
  const RectificationQuality q = meter.Finish(left.size());
  REQUIRE(q.matches.size() > 50);
  const double dy = -5 / 8.0;
  CHECK(q.signed_median_dy_px == Approx(dy).margin(0.005));
  CHECK(q.median_abs_dy_px == Approx(-dy).margin(0.005));
  CHECK(q.frac_dy_ge_1px < 0.02);
  REQUIRE(q.poly.size() == 6);
  CHECK(q.poly[0] == Approx(dy).margin(0.005));
  CHECK(q.poly_rms_px == Approx(-dy).margin(0.01));
  std::vector<double> dx;
  for (const auto& m : q.matches) dx.push_back(m.dx);
  CHECK(Percentile(dx, 50) == Approx(12.0).margin(0.005));
}

TEST_CASE("disparity metrics count as defined (all variant)", "[eval][disparity]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // gt:   10  20  30  nan | 40  50  60  70
  // est:  10.5 22.5 nan 5 | 44  50  nan 70.9
  cv::Mat gt = (cv::Mat_<float>(2, 4) << 10, 20, 30, nan, 40, 50, 60, 70);
  cv::Mat d = (cv::Mat_<float>(2, 4) << 10.5f, 22.5f, nan, 5, 44, 50, nan, 70.9f);
  const DisparityMetrics m = ComputeDisparityMetrics(d, gt);
  // 7 gt pixels; valid estimates 5 with errors 0.5, 2.5, 4, 0, 0.9; 2 invalid.
  CHECK(m.gt_pixels == 7);
  CHECK(m.density_pct == Approx(100.0 * 5 / 7));
  CHECK(m.bad1_pct == Approx(100.0 * (2 + 2) / 7));  // 2.5, 4 + 2 invalid
  CHECK(m.bad2_pct == Approx(100.0 * (2 + 2) / 7));
  CHECK(m.bad3_pct == Approx(100.0 * (1 + 2) / 7));
  CHECK(m.d1_pct == Approx(100.0 * (1 + 2) / 7));  // 4 > 3 and 4 > 5 % of 40
  CHECK(m.avgerr_px == Approx((0.5 + 2.5 + 4 + 0 + 0.9) / 5).epsilon(1e-6));
  CHECK(m.rms_px == Approx(std::sqrt((0.25 + 6.25 + 16 + 0 + 0.81) / 5)).epsilon(1e-6));
}

TEST_CASE("ground-truth disparity of a fronto-parallel plane is f B / Z", "[eval][disparity]") {
  StereoRig rig;
  rig.left = CameraModel(LensModel::kPinhole, {300, 300, 159.5, 119.5}, 320, 240);
  rig.right = rig.left;
  rig.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.5, 0, 0));
  const RectificationMaps maps = Rectify(rig);
  const Rectification& rect = maps.rect;
  cv::Mat depth(240, 320, CV_32F, cv::Scalar(6.0f)), gt, dy;
  GroundTruthDisparity(maps, rig, rig, depth, &gt, &dy);
  // Rectified with alpha 0 from identical pinholes: f' = f (stereoRectify may rescale slightly;
  // use the rectified focal length).
  const double expected = rect.f_px * 0.5 / 6.0;
  int n = 0;
  for (int v = 10; v < 230; v += 20)
    for (int u = 10; u < 310; u += 20) {
      REQUIRE(std::isfinite(gt.at<float>(v, u)));
      CHECK(gt.at<float>(v, u) == Approx(expected).margin(1e-3));
      CHECK(std::abs(dy.at<float>(v, u)) < 1e-3);
      ++n;
    }
  CHECK(n > 100);
  CHECK(rect.DepthFromDisparity(expected) == Approx(6.0).epsilon(1e-9));
}

TEST_CASE("target depth accounts for hull size and antenna offset", "[eval][depth]") {
  // Own ship at the origin heading north, camera looking along the bow; target antenna 50 m north,
  // 1.2 m above the hull centre, boat steaming east (so its starboard side, 1 m from the centre,
  // faces the camera): the visible hull surface is at 49 m.
  StereoRig rig;
  rig.left = CameraModel(LensModel::kPinhole, {1000, 1000, 319.5, 239.5}, 640, 480);
  rig.right = rig.left;
  rig.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-1.8, 0, 0));
  const Rectification rect = StereoRectify(rig);
  const LocalNed ned(63.4, 10.4, 0.0);
  std::vector<NavSample> ns(2);
  ns[0].t_ns = 0;
  ns[1].t_ns = 10'000'000'000;
  for (auto& s : ns) {
    s.lat_deg = 63.4;
    s.lon_deg = 10.4;
    s.std_north = 0.3;
    s.std_east = 0.3;
  }
  NavTrack nav(ns);
  nav.SetFrame(ned);
  std::vector<TargetSample> ts;
  for (int i = 0; i <= 10; ++i) {
    TargetSample s;
    s.t_ns = i * 1'000'000'000LL;
    ned.ToGeodetic(Eigen::Vector3d(50.0, -10.0 + 2.0 * i, -1.2), &s.lat_deg, &s.lon_deg, &s.alt_m);
    s.std_h = 0.4;
    ts.push_back(s);
  }
  TargetTrack target(ts);
  DepthContext ctx;
  ctx.nav = &nav;
  ctx.target = &target;
  ctx.spec.size_m = Eigen::Vector3d(5.0, 2.0, 1.5);
  ctx.spec.antenna_m = Eigen::Vector3d(0, 0, -1.2);
  Eigen::Matrix3d body_from_cam;
  body_from_cam << 0, 0, 1, 1, 0, 0, 0, 1, 0;  // cam z = bow, cam x = starboard, cam y = down
  ctx.body_from_cam0 = Rigid3(body_from_cam, Eigen::Vector3d::Zero());
  const int64_t t = 5'000'000'000;  // boat at east 0: straight ahead
  for (double z_stereo : {49.0, 50.0}) {
    const float d =
        static_cast<float>(rect.f_px * rect.baseline_m / z_stereo + (rect.cx1 - rect.cx2));
    cv::Mat disp(480, 640, CV_32F, cv::Scalar(d));
    const DepthFrame f = MeasureTargetDepth(ctx, rect, disp, t);
    INFO(f.reason);
    REQUIRE(f.reason.empty());
    CHECK(f.heading_from_course);
    CHECK(f.range_m == Approx(49.0).margin(1e-6));
    CHECK(f.error_m == Approx(z_stereo - 49.0).margin(1e-4));  // float disparity
    // Box 5 m long (east-west) at 49 m: about f * 5 / 49 = 102 px wide.
    CHECK(f.box.width == Approx(rect.f_px * 5.0 / 49.0).margin(3));
    CHECK(f.sigma_z_m == Approx(49.0 * 49.0 / (rect.f_px * 1.8) * 0.25).epsilon(1e-9));
  }
  // Outside the target track's time: not measured, with the reason.
  cv::Mat disp(480, 640, CV_32F, cv::Scalar(10.0f));
  CHECK_FALSE(MeasureTargetDepth(ctx, rect, disp, 11'000'000'000).reason.empty());
}

TEST_CASE("eval option NAME=CALDIR parsing", "[eval]") {
  CHECK(ParseNamedCal("ref=/a/b").first == "ref");
  CHECK(ParseNamedCal("ref=/a/b=c").second == "/a/b=c");
  CHECK_THROWS_AS(ParseNamedCal("/a/b"), InputError);
  CHECK_THROWS_AS(ParseNamedCal("=x"), InputError);
  CHECK_THROWS_AS(ParseNamedCal("a b=x"), InputError);
}

namespace {

CalibrationSummary WithFigures(double left_px, double right_px, double dy_px,
                               std::optional<double> bias_50_m, std::optional<bool> accepted) {
  CalibrationSummary c;
  c.accepted = accepted;
  c.projection_diff_to_truth = ProjectionDiffToTruth{};
  c.projection_diff_to_truth->left.median_px = left_px;
  c.projection_diff_to_truth->right.median_px = right_px;
  c.rectification.median_abs_dy_px = dy_px;
  c.depth_vs_truth_target = DepthSection{};
  DepthBinSummary b;
  b.bin.range_min_m = 50;
  b.bin.range_max_m = 100;
  b.bin.count = bias_50_m ? 5 : 0;
  b.bin.bias_m = bias_50_m.value_or(std::nan(""));
  c.depth_vs_truth_target->bins.push_back(b);
  return c;
}

}  // namespace

TEST_CASE("summary: which self-calibration is closer to truth, figure by figure", "[eval]") {
  Summary s;
  s.calibrations["truth"] = WithFigures(0, 0, 0.03, 0.2, std::nullopt);
  s.calibrations["reference"] = WithFigures(0.001, 0.001, 0.03, 0.2, std::nullopt);  // no verdict
  s.calibrations["sre"] = WithFigures(0.10, 0.40, 0.05, 0.5, true);
  s.calibrations["epipolar"] = WithFigures(0.20, 0.30, 0.035, std::nullopt, false);
  const std::vector<CloserToTruth> c = CompareWithTruth(s);
  // Depth: only sre has the 50-100 m bin, so that figure is not compared.
  REQUIRE(c.size() == 3);
  CHECK(c[0].figure.find("left") != std::string::npos);
  CHECK(c[0].closer == "sre");
  CHECK(c[1].closer == "epipolar");
  CHECK(c[2].closer == "epipolar");  // |0.035 - 0.03| < |0.05 - 0.03|
  CHECK(c[2].distance_to_truth.at("sre") == Approx(0.02));
  CHECK(c[0].distance_to_truth.count("reference") == 0);  // not a self-calibration
  CHECK(c[0].distance_to_truth.count("truth") == 0);

  s.calibrations["epipolar"] = WithFigures(0.20, 0.30, 0.035, 0.1, false);
  const std::vector<CloserToTruth> with_depth = CompareWithTruth(s);
  REQUIRE(with_depth.size() == 4);
  CHECK(with_depth[3].closer == "epipolar");  // |0.1 - 0.2| < |0.5 - 0.2|
  CHECK(with_depth[3].distance_to_truth.at("sre") == Approx(0.3));

  // Written and read back through summary.json's mapping.
  s.closer_to_truth = with_depth;
  const Summary back = SummaryFromJson(ToJson(s), "test");
  REQUIRE(back.closer_to_truth.size() == 4);
  CHECK(back.closer_to_truth[3].figure == with_depth[3].figure);
  CHECK(back.closer_to_truth[3].distance_to_truth.at("epipolar") == Approx(0.1));

  s.calibrations.erase("epipolar");  // one self-calibration: nothing to compare
  CHECK(CompareWithTruth(s).empty());
  s.calibrations.erase("truth");
  CHECK(CompareWithTruth(s).empty());
}

// The Parameters table's 1-sigma come from the typed state of calibration.json: a
// self-calibration's roll, pitch, yaw stand for right_from_left's rz, rx, ry (to first order,
// core/calibration_json.h SelfcalNameOfReference) and are shown in degrees.
TEST_CASE("parameter table: every 1-sigma of a self-calibration, the rotation's included",
          "[eval][compare]") {
  Calibration cal;
  cal.rig.left = CameraModel(LensModel::kPinhole, {500, 500, 320, 240}, 640, 480);
  cal.rig.right = cal.rig.left;
  cal.rig.right_from_left.translation = Eigen::Vector3d(-0.5, 0, 0);
  CalibrationState st;
  st.names = {"left.fx", "right.cx", "roll", "pitch", "yaw", "ty"};
  st.values = {500, 320, 0, 0, 0, 0};
  st.sigma = {0.5, 0.25, 1e-4, 2e-4, 3e-4, 0.01};
  CalibrationInfo info;
  info.method = "sre";
  info.state = st;
  cal.info = ToJson(info);
  std::map<std::string, double> sigma;
  for (const ParameterRow& r : ParameterTable(cal)) sigma[r.name] = r.sigma;
  CHECK(sigma.at("left.fx") == 0.5);
  CHECK(sigma.at("right.cx") == 0.25);
  CHECK(sigma.at("left.cx") == -1);  // not in the state: unknown
  CHECK(sigma.at("extr.rx_deg") == Approx(2e-4 * 180 / M_PI).epsilon(1e-12));
  CHECK(sigma.at("extr.ry_deg") == Approx(3e-4 * 180 / M_PI).epsilon(1e-12));
  CHECK(sigma.at("extr.rz_deg") == Approx(1e-4 * 180 / M_PI).epsilon(1e-12));
  CHECK(sigma.at("extr.ty_m") == 0.01);
  CHECK(sigma.at("extr.tx_m") == -1);  // the baseline length is held, not estimated
}
