// The do-no-harm acceptance test: residuals against OpenCV's rectification, the statistics
// against a hand computation, and the decisions on cases where it must accept and must reject.
#include "selfcal/acceptance.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

#include "core/error.h"
#include "tests/selfcal/stereo_matches.h"
#include "tests/selfcal/synthetic.h"

namespace stereocal::selfcal {
namespace {

using test::MakeMatches;

StereoRig WithPitch(const StereoRig& rig, double pitch_deg) {
  RigState s = RigState::FromRig(rig);
  s.rotation[kPitch] += pitch_deg / kRadToDeg;
  return s.ToRig();
}

bool HasReason(const Acceptance& a, const std::string& word) {
  for (const std::string& r : a.reasons)
    if (r.find(word) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("acceptance: split holds out every 5th pair, deterministically", "[acceptance]") {
  const FrameSplit s = SplitFrames(12);
  CHECK(s.held_out == std::vector<int>{4, 9});
  CHECK(s.solve.size() == 10);
  CHECK(SplitFrames(4).held_out.empty());
  CHECK(SplitFrames(6, 3).held_out == std::vector<int>{2, 5});
  CHECK_THROWS_AS(SplitFrames(10, 1), InputError);
}

TEST_CASE("acceptance: data-supported move sigma", "[acceptance]") {
  CHECK(DataSupportedMoveSigma(0.2, 0.1) == Approx(std::sqrt(0.03)));
  CHECK(DataSupportedMoveSigma(0.1, 0.2) == 0.0);
  CHECK(std::isinf(DataSupportedMoveSigma(0.0, 0.1)));
  CHECK(std::isinf(DataSupportedMoveSigma(std::numeric_limits<double>::infinity(), 0.1)));
}

// Independent: OpenCV's stereoRectify and iterative undistortion give rectified normalised
// coordinates (xl, yl), (xr, yr); there the epipolar planes contain the x axis, and the right
// ray's angle off the plane of the left ray is asin(((0, 1, -yl) / |.|) . (xr, yr, 1) / |.|).
TEST_CASE("acceptance: held-out residual equals the off-plane angle after OpenCV rectification",
          "[acceptance]") {
  const StereoRig rig = test::PerturbedRig(test::TrueRig());
  const StereoRig truth = test::TrueRig();
  const std::vector<HeldOutMatch> m = MakeMatches(truth, 1, 200, 0.3, 7);
  const std::vector<double> r = HeldOutResidualsPx(m, rig, 1.0);
  cv::Mat K1, K2, Rm, T;
  cv::eigen2cv(rig.left.K(), K1);
  cv::eigen2cv(rig.right.K(), K2);
  cv::eigen2cv(Eigen::Matrix3d(rig.right_from_left.RotationMatrix()), Rm);
  cv::eigen2cv(Eigen::Vector3d(rig.right_from_left.translation), T);
  const cv::Mat D1(rig.left.Distortion(), true), D2(rig.right.Distortion(), true);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K1, D1, K2, D2, cv::Size(rig.left.width, rig.left.height), Rm, T, R1, R2, P1,
                    P2, Q, 0, 0);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-14);
  double max_diff = 0, max_abs = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    std::vector<cv::Point2d> pl{{m[i].left.x(), m[i].left.y()}},
        pr{{m[i].right.x(), m[i].right.y()}};
    std::vector<cv::Point2d> nl, nr;
    cv::undistortPoints(pl, nl, K1, D1, R1, cv::noArray(), crit);
    cv::undistortPoints(pr, nr, K2, D2, R2, cv::noArray(), crit);
    const Eigen::Vector3d n(0, 1, -nl[0].y), vr(nr[0].x, nr[0].y, 1);
    const double expected = std::asin(n.normalized().dot(vr.normalized()));
    REQUIRE(std::isfinite(r[i]));
    max_diff = std::max(max_diff, std::abs(std::abs(r[i]) - std::abs(expected)));
    max_abs = std::max(max_abs, std::abs(expected));
  }
  CHECK(max_abs > 1e-4);   // the perturbed rig really leaves vertical disparity
  CHECK(max_diff < 1e-8);  // radians; 1e-5 px at f = 1240
}

TEST_CASE("acceptance: figures equal a hand computation with the frame-clustered error",
          "[acceptance]") {
  // Rectified pinhole rig, f = 1000, baseline along x: a left match at the principal point has
  // the epipolar plane y = 0 (normal (0, 1, 0)); with the right camera pitched by -a the normal in
  // the right frame is Rx(-a) (0, 1, 0). Residual = f asin(unit right ray . normal).
  StereoRig rig;
  rig.left = CameraModel(LensModel::kPinhole, {1000, 1000, 500, 400}, 1000, 800);
  rig.right = rig.left;
  rig.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-1, 0, 0));
  // Vertical offsets shared per frame plus a little per-match spread; six frames.
  std::vector<HeldOutMatch> m;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::vector<double> e0;
  // Per-frame offsets on both sides of the 0.4 px the new rig removes, so the improvement differs
  // from frame to frame (the case the clustered error is for).
  const double frame_offset[6] = {0.5, 1.5, 0.1, -0.3, 0.8, 0.2};
  for (int f = 0; f < 6; ++f)
    for (int i = 0; i < 20; ++i) {
      HeldOutMatch h;
      h.frame = f;
      h.left = Eigen::Vector2d(500, 400);
      const double e = frame_offset[f] + 0.05 * uni(rng);
      h.right = Eigen::Vector2d(490, 400 + e);
      e0.push_back(e);
      m.push_back(h);
    }
  // The "new" rig: pitch that removes dy = 0.4 px at the centre (rotation about x).
  StereoRig updated = rig;
  const double a = std::atan(0.4 / 1000.0);
  updated.right_from_left.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()));
  std::vector<double> d;
  double sum = 0;
  for (double e : e0) {
    const Eigen::Vector3d v(-10, e, 1000);
    const double r0 = std::asin(v.normalized().y());
    const Eigen::Vector3d n1 =
        Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 1, 0);
    const double r1 = std::asin(v.normalized().dot(n1));
    d.push_back(1000 * (std::abs(r0) - std::abs(r1)));
    sum += d.back();
  }
  const double mean = sum / d.size();
  double ss = 0;
  for (int f = 0; f < 6; ++f) {
    double s = 0;
    for (int i = 0; i < 20; ++i) s += d[f * 20 + i] - mean;
    ss += s * s;
  }
  const double se = std::sqrt(6.0 / 5.0 * ss) / d.size();
  AcceptanceOptions o;
  o.min_matches = 100;
  const Acceptance res = TestAcceptance(m, rig, updated, {}, o);
  CHECK(res.matches == 120);
  CHECK(res.frames == 6);
  CHECK(res.mean_drop_px == Approx(mean).epsilon(1e-9));
  CHECK(res.se_px == Approx(se).epsilon(1e-6));
  CHECK(res.z == Approx(mean / se).epsilon(1e-6));
  // An ordinary per-match standard error would be far smaller (the per-frame offsets are shared).
  double var = 0;
  for (double x : d) var += (x - mean) * (x - mean);
  CHECK(std::sqrt(var / (d.size() - 1) / d.size()) < 0.5 * se);
}

TEST_CASE("acceptance: a real correction is accepted", "[acceptance]") {
  const StereoRig truth = test::TrueRig();
  const StereoRig initial = WithPitch(truth, 0.05);  // ~1 px of vertical disparity
  const auto m = MakeMatches(truth, 10, 60, 0.2, 11);
  const Acceptance a =
      TestAcceptance(m, initial, truth, {{"pitch", -0.05 / kRadToDeg, 0.1 / kRadToDeg}});
  INFO(a.ToJson().dump(1));
  CHECK(a.accepted);
  CHECK(a.reasons.empty());
  CHECK(a.initial_median_px > 0.5);
  CHECK(a.new_median_px < 0.3);
  CHECK(a.relative_drop > 0.5);
  CHECK(a.z > 3.09);
  CHECK(a.ToJson()["accepted"] == true);
}

TEST_CASE("acceptance: nothing to improve keeps the initial calibration", "[acceptance]") {
  const StereoRig truth = test::TrueRig();
  const auto m = MakeMatches(truth, 10, 60, 0.2, 12);
  // The new calibration is the truth moved by what a solve on other frames' noise would do.
  const StereoRig updated = WithPitch(truth, 0.002);
  const Acceptance a =
      TestAcceptance(m, truth, updated, {{"pitch", 0.002 / kRadToDeg, 0.1 / kRadToDeg}});
  CHECK_FALSE(a.accepted);
  CHECK(HasReason(a, "no significant improvement"));
  // Identical calibrations: no improvement at all.
  const Acceptance same = TestAcceptance(m, truth, truth, {});
  CHECK_FALSE(same.accepted);
  CHECK(same.relative_drop == 0.0);
}

TEST_CASE("acceptance: an improvement too small to matter is not accepted", "[acceptance]") {
  // 1 % of the initial pitch error removed: significant without noise, below the 2 % drop.
  const StereoRig truth = test::TrueRig();
  const auto m = MakeMatches(truth, 20, 200, 0.0, 13);
  const StereoRig initial = WithPitch(truth, 0.0100);
  const StereoRig updated = WithPitch(truth, 0.0099);
  const Acceptance a = TestAcceptance(m, initial, updated, {});
  CHECK(a.z > 3.09);
  CHECK(a.relative_drop < 0.02);
  CHECK_FALSE(a.accepted);
}

TEST_CASE("acceptance: a move beyond what the data support is refused", "[acceptance]") {
  const StereoRig truth = test::TrueRig();
  const StereoRig initial = WithPitch(truth, 0.05);
  const auto m = MakeMatches(truth, 10, 60, 0.2, 14);
  const Acceptance a = TestAcceptance(m, initial, truth,
                                      {{"pitch", -0.05 / kRadToDeg, 0.1 / kRadToDeg},
                                       {"right.fx", 3.0, 0.5},
                                       {"left.fy", 0.1, 0.0}});
  CHECK_FALSE(a.accepted);
  CHECK(HasReason(a, "right.fx"));
  CHECK(HasReason(a, "left.fy"));
  CHECK_FALSE(HasReason(a, "pitch"));
  REQUIRE(a.moves.size() == 3);
  CHECK(a.moves[1].ratio == Approx(6.0));
  CHECK_FALSE(a.moves[1].ok);
  CHECK(a.ToJson()["parameters"][2]["ratio"].is_null());  // infinite: the data support no move
  // 4 sigma exactly is allowed (k = 4).
  CHECK(TestAcceptance(m, initial, truth, {{"right.fx", 2.0, 0.5}}).accepted);
}

TEST_CASE("acceptance: too few held-out matches and bad moves", "[acceptance]") {
  const StereoRig truth = test::TrueRig();
  const auto m = MakeMatches(truth, 1, 30, 0.2, 15);
  const Acceptance a = TestAcceptance(m, WithPitch(truth, 0.05), truth, {});
  CHECK_FALSE(a.accepted);
  CHECK(HasReason(a, "too few held-out matches"));
  CHECK(TestAcceptance({}, truth, truth, {}).reasons.size() == 1);
  CHECK_THROWS_AS(TestAcceptance(m, truth, truth, {{"yaw", 0.1, -1.0}}), InputError);
  CHECK_THROWS_AS(TestAcceptance(m, truth, truth, {{"yaw", NAN, 1.0}}), InputError);
  AcceptanceOptions bad;
  bad.max_move_sigmas = 0;
  CHECK_THROWS_AS(TestAcceptance(m, truth, truth, {}, bad), InputError);
}

}  // namespace stereocal::selfcal
