// Epipolar self-calibration: the residual's Jacobian against central differences, recovery of a
// perturbed rotation and focal ratio from synthetic matches (exact without noise; within 3 sigma
// with noise and 20 % outliers), the filter, and the --free parsing.
// Ceres pulls in glog, whose CHECK macro would shadow Catch's: include it first and drop it.
#include "selfcal/epipolar_calibrator.h"
#undef CHECK

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>

#include "core/error.h"
#include "tests/selfcal/stereo_matches.h"
#include "tests/selfcal/synthetic.h"
#include "tests/test_util.h"

namespace stereocal::selfcal {
namespace {

// The initial calibration: the truth with its rotation and right focal length perturbed (the
// baseline direction and the left camera are what the method holds, so they stay true).
StereoRig PerturbedInit(const StereoRig& truth) {
  RigState s = RigState::FromRig(truth);
  s.rotation[kYaw] += 0.05 / kRadToDeg;
  s.rotation[kPitch] -= 0.03 / kRadToDeg;
  s.rotation[kRoll] += 0.04 / kRadToDeg;
  s.right[0] *= 1.003;
  s.right[1] *= 1.003;
  return s.ToRig();
}

std::vector<StereoMatch> ToStereo(const std::vector<HeldOutMatch>& m) {
  std::vector<StereoMatch> out;
  for (const HeldOutMatch& h : m) out.push_back({h.frame, h.left, h.right});
  return out;
}

EpipolarSolveOptions Options(const StereoRig& init, bool prior) {
  EpipolarSolveOptions o;
  o.free_params = ParseEpipolarFree("default");
  o.prior_enabled = prior;
  o.prior_mean = EpipolarStateFromRig(init);
  o.prior_sigma = {{"roll", 0.2 / kRadToDeg}, {"pitch", 0.2 / kRadToDeg},
                   {"yaw", 0.2 / kRadToDeg},  {"right.focal_ratio", 0.007},
                   {"right.cx", 0.1},         {"right.cy", 0.1}};
  return o;
}

}  // namespace

TEST_CASE("epipolar: residual Jacobian equals central differences", "[epipolar]") {
  const StereoRig truth = test::TrueRig();
  const StereoRig init = PerturbedInit(truth);
  const EpipolarFixed fixed = EpipolarFixedFromRig(init);
  const auto m = test::MakeMatches(truth, 1, 5, 0.3, 3);
  std::array<double, kEpipolarStateSize> x = EpipolarStateFromRig(init);
  for (const HeldOutMatch& h : m) {
    std::unique_ptr<ceres::CostFunction> cost(
        MakeEpipolarCost(fixed, init.left, h.left, h.right, 1.0));
    REQUIRE(cost);
    double r = 0, J[kEpipolarStateSize];
    const double* params[] = {x.data()};
    double* jac[] = {J};
    REQUIRE(cost->Evaluate(params, &r, jac));
    double r_px = 0;
    REQUIRE(EpipolarResidualPx(fixed, init.left, h.left, h.right, x.data(), &r_px));
    CHECK(r == Approx(r_px).margin(1e-12));
    const Eigen::VectorXd x0 = Eigen::Map<Eigen::VectorXd>(x.data(), kEpipolarStateSize);
    const Eigen::MatrixXd Jn = stereocal::test::NumericJacobian(
        [&](const Eigen::VectorXd& xv) {
          double v = 0;
          EpipolarResidualPx(fixed, init.left, h.left, h.right, xv.data(), &v);
          return Eigen::VectorXd::Constant(1, v);
        },
        x0, 1e-7);
    for (int k = 0; k < kEpipolarStateSize; ++k) {
      INFO("parameter " << k);
      CHECK(J[k] == Approx(Jn(0, k)).epsilon(1e-5).margin(1e-6 * Jn.row(0).cwiseAbs().maxCoeff()));
    }
    // Pixel scale: a rotation about the baseline of 1 / fy_left rad moves the residual by ~1 px.
    CHECK(std::abs(J[kEpiPitch]) / fixed.left[1] == Approx(1.0).epsilon(0.2));
  }
}

TEST_CASE("epipolar: noise-free matches recover the rotation and focal ratio exactly",
          "[epipolar]") {
  const StereoRig truth = test::TrueRig();
  const StereoRig init = PerturbedInit(truth);
  const auto m = ToStereo(test::MakeMatches(truth, 10, 60, 0.0, 5));
  const EpipolarSolution sol = SolveEpipolar(m, init, Options(init, false), 1);
  const auto xt = EpipolarStateFromRig(truth);
  for (int k = 0; k <= kEpiFocalRatio; ++k) CHECK(std::abs(sol.x[k] - xt[k]) < 1e-9);
  CHECK(sol.median_abs_after_px < 1e-6);
  CHECK(sol.median_abs_before_px > 0.3);
  // The rig built from the state has the true right camera focal lengths.
  const StereoRig est = RigFromEpipolarState(init, sol.x);
  CHECK(est.right.fy() == Approx(truth.right.fy()).epsilon(1e-9));
  CHECK(est.right.fx() == Approx(truth.right.fx()).epsilon(1e-9));
}

TEST_CASE("epipolar: noise and 20 % outliers stay within 3 sigma of the truth", "[epipolar]") {
  const StereoRig truth = test::TrueRig();
  const StereoRig init = PerturbedInit(truth);
  const auto m = ToStereo(test::MakeMatches(truth, 10, 80, 0.3, 9, 0.2));
  const EpipolarSolveOptions o = Options(init, true);
  const EpipolarSolution sol = SolveEpipolar(m, init, o, 1);
  const auto xt = EpipolarStateFromRig(truth);
  for (int k = 0; k <= kEpiFocalRatio; ++k) {
    const std::string& n = EpipolarParamNames()[k];
    INFO(n << ": error " << sol.x[k] - xt[k] << ", sigma " << sol.sigma.at(n));
    CHECK(std::abs(sol.x[k] - xt[k]) < 3 * sol.sigma.at(n));
    CHECK(sol.sigma.at(n) < 0.2 * o.prior_sigma.at(n));  // the data, not the prior, decide
  }
  CHECK(sol.inliers < 0.85 * m.size());  // the outliers were found
  CHECK(sol.inliers > 0.7 * m.size());
  REQUIRE(sol.observability.size() == 4);
  for (const auto& r : sol.observability) CHECK_FALSE(r.held_by_prior);
}

TEST_CASE("epipolar: a free right principal point is held by the prior against yaw", "[epipolar]") {
  const StereoRig truth = test::TrueRig();
  const auto m = ToStereo(test::MakeMatches(truth, 10, 60, 0.3, 21));
  EpipolarSolveOptions o = Options(truth, true);
  o.free_params = ParseEpipolarFree("all");
  const EpipolarSolution sol = SolveEpipolar(m, truth, o, 1);
  bool cx_held = false;
  for (const auto& r : sol.observability)
    if (r.name == "right.cx") cx_held = r.held_by_prior;
  CHECK(cx_held);  // right cx shifts the disparity like yaw: the data cannot separate them
  CHECK(sol.weakest_direction.find("right.cx") != std::string::npos);
}

TEST_CASE(
    "epipolar: the consider covariance of a held parameter equals re-solving and covers "
    "its error",
    "[epipolar]") {
  const StereoRig truth = test::TrueRig();
  const std::vector<StereoMatch> m = ToStereo(test::MakeMatches(truth, 10, 200, 0.3, 11));
  // The initial calibration's right cy is 0.5 px off and held: pitch absorbs it.
  auto with_right_cy = [](const StereoRig& rig, double offset_px) {
    RigState s = RigState::FromRig(rig);
    s.right[3] += offset_px;
    return s.ToRig();
  };
  const StereoRig init = with_right_cy(PerturbedInit(truth), 0.5);
  EpipolarSolveOptions o = Options(init, true);
  const EpipolarSolution plain = SolveEpipolar(m, init, o, 1);
  o.held.names = {"right.cy", "left.cx"};
  o.held.covariance = Eigen::Vector2d(0.5 * 0.5, 0.2 * 0.2).asDiagonal();
  const EpipolarSolution with = SolveEpipolar(m, init, o, 1);
  // The estimate is the same; only its covariance grows.
  for (int k = 0; k < kEpipolarStateSize; ++k) CHECK(with.x[k] == plain.x[k]);

  // Independent of the linearisation: the whole solve repeated with the held value moved.
  std::vector<int> free_index;
  for (int k : {kEpiRoll, kEpiPitch, kEpiYaw, kEpiFocalRatio}) free_index.push_back(k);
  const Eigen::MatrixXd G = HeldSensitivity(m, std::vector<int>(), init, with.x, free_index,
                                            o.held.names, 1.0, Eigen::MatrixXd::Zero(4, 4));
  CHECK(G.rows() == 4);
  CHECK(G.cwiseAbs().maxCoeff() == 0);  // no matches: no sensitivity
  EpipolarSolveOptions plain_o = Options(init, true);
  const double d = 0.05;
  const EpipolarSolution up = SolveEpipolar(m, with_right_cy(init, d), plain_o, 1);
  const EpipolarSolution down = SolveEpipolar(m, with_right_cy(init, -d), plain_o, 1);
  const double dpitch_dcy = (up.x[kEpiPitch] - down.x[kEpiPitch]) / (2 * d);
  INFO("d pitch / d right.cy by re-solving: " << dpitch_dcy << " rad/px");
  REQUIRE(std::abs(dpitch_dcy) > 1e-4);  // ~ 1 / fy: the coupling is real
  const double consider_pitch = std::sqrt(with.consider_covariance(1, 1));
  const double expected_pitch_share = 0.5 * std::abs(dpitch_dcy);
  // right.cy dominates the pitch share (left.cx barely moves pitch).
  CHECK(consider_pitch == Approx(expected_pitch_share).epsilon(0.05));

  // Coverage: the pitch error is many of the plain sigmas but within 3 of the considered ones.
  const double err = std::abs(with.x[kEpiPitch] - EpipolarStateFromRig(truth)[kEpiPitch]);
  INFO("pitch error " << err << " rad, plain sigma " << plain.sigma.at("pitch")
                      << ", with the held right cy " << with.sigma.at("pitch"));
  CHECK(err > 3 * plain.sigma.at("pitch"));
  CHECK(err < 3 * with.sigma.at("pitch"));
  CHECK(with.observability[1].consider_sigma == Approx(consider_pitch));
}

TEST_CASE("epipolar: the per-epoch filter converges to the truth", "[epipolar]") {
  const StereoRig truth = test::TrueRig();
  const StereoRig init = PerturbedInit(truth);
  const auto m = ToStereo(test::MakeMatches(truth, 8, 60, 0.3, 31));
  std::vector<EpipolarEpoch> epochs;
  const EpipolarSolution sol = SolveEpipolarIncremental(
      m, init, Options(init, true), [&](const EpipolarEpoch& e) { epochs.push_back(e); }, 1);
  REQUIRE(epochs.size() == 8);
  CHECK(epochs.back().sigma.at("yaw") < epochs.front().sigma.at("yaw"));
  const auto xt = EpipolarStateFromRig(truth);
  for (int k = 0; k <= kEpiFocalRatio; ++k) {
    const std::string& n = EpipolarParamNames()[k];
    INFO(n);
    CHECK(std::abs(sol.x[k] - xt[k]) < 3 * sol.sigma.at(n));
  }
}

TEST_CASE("epipolar: --free names what stereo matches can see", "[epipolar]") {
  CHECK(ParseEpipolarFree("default") ==
        std::vector<std::string>{"roll", "pitch", "yaw", "right.focal_ratio"});
  CHECK(ParseEpipolarFree("default,-roll,right.cx") ==
        std::vector<std::string>{"pitch", "yaw", "right.focal_ratio", "right.cx"});
  CHECK(ParseEpipolarFree("all").size() == 6);
  CHECK_THROWS_AS(ParseEpipolarFree("left.fx"), InputError);
  CHECK_THROWS_AS(ParseEpipolarFree("ty"), InputError);
  CHECK_THROWS_AS(ParseEpipolarFree("-default"), InputError);
  CHECK(ParseEpipolarFree("right.principal_point,-right.cy") ==
        std::vector<std::string>{"right.cx"});
  const StereoRig truth = test::TrueRig();
  CHECK_THROWS_AS(SolveEpipolar({}, truth, Options(truth, true), 1), RuntimeFailure);
}

TEST_CASE("epipolar: a vertical warp the model lacks raises the floor and holds yaw",
          "[epipolar]") {
  // The right pixels get a vertical-only displacement, as a rectification residual of a real
  // drive has: a saddle (shaped like yaw) plus an x^2 part (not in the model). The x^2 part's
  // RMS beyond the model is what the floor must measure; with it, yaw's systematic sigma exceeds
  // its prior and yaw is held at the initial calibration, while roll, pitch and the focal ratio,
  // whose patterns are first order, are still recovered. Without the warp nothing is held.
  const StereoRig truth = test::TrueRig();
  const StereoRig init = PerturbedInit(truth);
  const auto clean = ToStereo(test::MakeMatches(truth, 10, 200, 0.3, 31));
  const double f = truth.right.fy(), cx = truth.right.cx(), cy = truth.right.cy();
  const double saddle = -0.004, bow = -0.004;  // per unit of normalised x y and x^2
  std::vector<StereoMatch> warped = clean;
  double sum = 0, sum2 = 0;
  for (StereoMatch& m : warped) {
    const double xn = (m.qr.x() - cx) / f, yn = (m.qr.y() - cy) / f;
    // x^2 about 1/12, its mean over the image width (a constant would be pitch's).
    const double bow_px = f * bow * (xn * xn - 1.0 / 12);
    m.qr.y() += f * saddle * xn * yn + bow_px;
    sum += bow_px;
    sum2 += bow_px * bow_px;
  }
  const double n = static_cast<double>(warped.size());
  const double bow_std = std::sqrt(sum2 / n - std::pow(sum / n, 2));  // the x^2 part about its mean
  const EpipolarSolveOptions o = Options(init, true);
  const auto xt = EpipolarStateFromRig(truth), x0 = EpipolarStateFromRig(init);

  const EpipolarSolution free = SolveEpipolar(clean, init, o, 1);
  for (const auto& r : free.observability) CHECK_FALSE(r.held_by_prior);
  CHECK(free.systematic_floor_px == Approx(0.01 * std::sqrt(2.0)));  // the option's: no warp
  CHECK(std::abs(free.x[kEpiYaw] - xt[kEpiYaw]) < 3 * free.sigma.at("yaw"));

  const EpipolarSolution held = SolveEpipolar(warped, init, o, 1);
  INFO("structured " << held.structured_residual_px << " px, x^2 part's std " << bow_std);
  CHECK(held.structured_residual_px > 0.6 * bow_std);
  CHECK(held.structured_residual_px < 1.2 * bow_std);
  for (const auto& r : held.observability) {
    INFO(r.name << ": systematic " << r.systematic_sigma << ", prior " << r.prior_sigma);
    CHECK(r.held_by_prior == (r.name == "yaw"));
    if (r.name == "yaw") CHECK(r.held_reason.find("less well than the prior") != std::string::npos);
  }
  CHECK(held.x[kEpiYaw] == x0[kEpiYaw]);
  CHECK(held.sigma.at("yaw") == Approx(o.prior_sigma.at("yaw")));
  CHECK(std::abs(held.x[kEpiYaw] - xt[kEpiYaw]) < held.sigma.at("yaw"));
  for (int k : {kEpiRoll, kEpiPitch}) CHECK(std::abs(held.x[k] - xt[k]) < 0.02 / kRadToDeg);
}

}  // namespace stereocal::selfcal

namespace stereocal::selfcal {

TEST_CASE("free coordinates: one vocabulary, a name means the same coordinates in both methods",
          "[epipolar]") {
  const std::vector<std::string> rotation{"roll", "pitch", "yaw"};
  CHECK(ParseEpipolarFree("rotation") == rotation);
  CHECK(ParseFreeParams(LensModel::kOpenCV5, "rotation") == rotation);
  CHECK(ParseFreeParams(LensModel::kOpenCV5, "extrinsics") ==
        std::vector<std::string>{"roll", "pitch", "yaw", "ty", "tz"});
  CHECK(ParseFreeParams(LensModel::kOpenCV5, "right.principal_point") ==
        std::vector<std::string>{"right.cx", "right.cy"});
  // What a method cannot estimate is refused by name, also inside a group.
  CHECK_THROWS_WITH(ParseEpipolarFree("extrinsics"),
                    Catch::Matchers::Contains("'ty' (in 'extrinsics')") &&
                        Catch::Matchers::Contains("--method epipolar"));
  CHECK_THROWS_WITH(ParseEpipolarFree("default,nav_dt"), Catch::Matchers::Contains("'nav_dt'"));
  // The right image's saddle is, to the coplanarity alone, a yaw: the method refuses it.
  CHECK_THROWS_WITH(ParseEpipolarFree("default,right.vertical_saddle"),
                    Catch::Matchers::Contains("'right.vertical_saddle'") &&
                        Catch::Matchers::Contains("--method epipolar"));
  CHECK_THROWS_WITH(ParseFreeParams(LensModel::kOpenCV5, "default,right.focal_ratio"),
                    Catch::Matchers::Contains("'right.focal_ratio'") &&
                        Catch::Matchers::Contains("--method sre"));
  // Removing what the method does not estimate changes nothing.
  CHECK(ParseEpipolarFree("default,-ty") == ParseEpipolarFree("default"));
  CHECK_THROWS_WITH(ParseEpipolarFree("bogus"), Catch::Matchers::Contains("unknown"));
}

}  // namespace stereocal::selfcal
