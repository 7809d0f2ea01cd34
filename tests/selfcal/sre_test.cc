// Numerical core of SRE self-calibration on synthetic data (tests/selfcal/synthetic.h).
// Ceres pulls in glog, whose CHECK macro would shadow Catch's: include it first and drop it.
#include "selfcal/sre_cost.h"
#undef CHECK

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "selfcal/rig_state.h"
#include "selfcal/sre_solver.h"
#include "tests/selfcal/synthetic.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::selfcal;
using namespace stereocal::selfcal::test;

namespace {

SreSolveOptions DefaultOptions(const RigState& reference) {
  SreSolveOptions o;
  o.free_params = ParseFreeParams(reference.lens, "default");
  o.prior.mean = reference;
  for (const std::string& n : o.free_params) o.prior.sigma[n] = DefaultDriftSigma(n, reference);
  // The synthetic navigation's noise (white, 1 cm / 0.003 deg): the correction priors say so.
  o.nav_prior = NavPriorForm::kWhite;
  o.nav_position_sigma = 0.02;
  o.nav_attitude_sigma_deg = 0.005;
  return o;
}

// Noise-free synthetic data of the given size.
SyntheticOptions NoiseFree(int epochs, int gap, int per_epoch) {
  SyntheticOptions so;
  so.epochs = epochs;
  so.gap = gap;
  so.per_epoch = per_epoch;
  return so;
}

// The noisy synthetic geometry of the recovery tests (0.3 px, 1 cm / 0.003 deg navigation noise)
// and the solve options that match its noise.
SyntheticOptions Noisy(int per_epoch) {
  SyntheticOptions so = NoiseFree(24, 4, per_epoch);
  so.pixel_noise = 0.3;
  so.nav_position_noise = 0.01;
  so.nav_attitude_noise_deg = 0.003;
  return so;
}
SreSolveOptions NoisyOptions(const RigState& reference) {
  SreSolveOptions o = DefaultOptions(reference);
  o.pixel_sigma = 0.3;
  o.motion_sigma = 0.015;
  // Synthetic observations carry no systematic error, and these tests are about what the
  // statistics recover (a 0.3 % common focal change on a rig moving along its baseline); the
  // systematic floor's holds have their own test (focal_prior_test.cc).
  o.systematic_px = 0;
  return o;
}

// A noisy session on TrueRig() solved from the truth twice: with the free set `held` (a nuisance
// held at 0) and with `free` (the nuisance estimated), each free parameter with its documented
// prior.
struct HeldAndFree {
  RigState truth;
  SreSolution held, free;
};
HeldAndFree SolveHeldAndFree(const SyntheticOptions& so, const std::string& held,
                             const std::string& free) {
  const Synthetic syn = MakeSynthetic(TrueRig(), so);
  const RigState truth = RigState::FromRig(TrueRig());
  auto solve = [&](const std::string& spec) {
    SreSolveOptions o = NoisyOptions(truth);
    o.free_params = ParseFreeParams(truth.lens, spec);
    for (const std::string& n : o.free_params) o.prior.sigma[n] = DefaultDriftSigma(n, truth);
    return SolveSre(syn.data, truth, o, 1);
  };
  return {truth, solve(held), solve(free)};
}

// The self-calibration targets (relative yaw 0.01 deg, roll/pitch 0.02 deg, fx/fy 0.2 %, cx/cy 3
// px).
void CheckWithinThresholds(const RigState& est, const RigState& truth) {
  CHECK(std::abs(est.rotation[kYaw] - truth.rotation[kYaw]) * kRadToDeg < 0.01);
  CHECK(std::abs(est.rotation[kPitch] - truth.rotation[kPitch]) * kRadToDeg < 0.02);
  CHECK(std::abs(est.rotation[kRoll] - truth.rotation[kRoll]) * kRadToDeg < 0.02);
  for (int c = 0; c < 2; ++c) {
    const auto& e = c == 0 ? est.left : est.right;
    const auto& t = c == 0 ? truth.left : truth.right;
    CHECK(std::abs(e[0] / t[0] - 1) < 0.002);
    CHECK(std::abs(e[1] / t[1] - 1) < 0.002);
    CHECK(std::abs(e[2] - t[2]) < 3);
    CHECK(std::abs(e[3] - t[3]) < 3);
  }
}

}  // namespace

TEST_CASE("SRE state round-trips a stereo rig", "[selfcal]") {
  const StereoRig rig = TrueRig();
  const RigState s = RigState::FromRig(rig);
  const StereoRig back = s.ToRig();
  CHECK(RotationAngleBetween(back.right_from_left.rotation, rig.right_from_left.rotation) < 1e-12);
  CHECK((back.right_from_left.translation - rig.right_from_left.translation).norm() < 1e-12);
  CHECK(s.baseline_length == Approx(1.8).epsilon(1e-12));
  CHECK(s.rotation[kYaw] * kRadToDeg == Approx(-2.0).epsilon(1e-9));
  // The right camera's optical axis in the left frame turned by yaw about y (independent check).
  const Eigen::Vector3d axis =
      rig.right_from_left.RotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  CHECK(std::atan2(axis.x(), axis.z()) * kRadToDeg == Approx(-2.0).margin(0.01));
}

TEST_CASE("Free-parameter lists are parsed by name", "[selfcal]") {
  const auto def = ParseFreeParams(LensModel::kOpenCV5, "default");
  CHECK(def.size() == 20);  // 7 + 7 intrinsics, roll pitch yaw ty tz, right.vertical_saddle
  CHECK(std::find(def.begin(), def.end(), "left.p1") == def.end());
  CHECK(std::find(def.begin(), def.end(), "right.k3") != def.end());
  CHECK(def.back() == "right.vertical_saddle");
  const auto less = ParseFreeParams(LensModel::kOpenCV5, "default,-k3,-tz");
  CHECK(less.size() == 17);
  // The saddle is no camera parameter: the "right" group is the right camera's intrinsics.
  const auto right = ParseFreeParams(LensModel::kOpenCV5, "right");
  CHECK(std::find(right.begin(), right.end(), "right.vertical_saddle") == right.end());
  CHECK(right.size() == 9);
  CHECK(ParseFreeParams(LensModel::kOpenCV5, "yaw,pitch,left.fx").size() == 3);
  CHECK_THROWS_AS(ParseFreeParams(LensModel::kOpenCV5, "default,bogus"), InputError);
  CHECK_THROWS_AS(RobustLoss::Parse("tukey:2"), InputError);
  CHECK_THROWS_AS(RobustLoss::Parse("cauchy:x"), InputError);
  CHECK(RobustLoss::Parse("huber:1.5").scale == 1.5);
}

TEST_CASE("SRE and coplanarity residuals are zero at truth on noise-free data", "[selfcal]") {
  const StereoRig rig = TrueRig();
  const Synthetic syn = MakeSynthetic(rig, NoiseFree(10, 3, 30));
  REQUIRE(syn.data.triplets.size() > 300);
  const RigState truth = RigState::FromRig(rig);
  double max_sre = 0, max_cop = 0;
  for (double r : SreResiduals(syn.data, truth)) max_sre = std::max(max_sre, std::abs(r));
  for (double r : CoplanarityResiduals(syn.data, truth)) max_cop = std::max(max_cop, std::abs(r));
  CHECK(max_sre < 1e-9);  // log range ratio
  CHECK(max_cop < 1e-9);  // px
  // ... and clearly not zero at a perturbed rig.
  const RigState off = RigState::FromRig(PerturbedRig(rig));
  double sum_sre = 0;
  for (double r : SreResiduals(syn.data, off)) sum_sre += std::abs(r);
  CHECK(sum_sre / syn.data.triplets.size() > 1e-4);
}

TEST_CASE("A triplet's epipolar distances are zero at truth and see an off-line observation",
          "[selfcal]") {
  const StereoRig rig = TrueRig();
  const Synthetic syn = MakeSynthetic(rig, NoiseFree(8, 3, 20));
  const RigState truth = RigState::FromRig(rig);
  double worst = 0;
  for (const Triplet& t : syn.data.triplets) {
    double ab, cb;
    REQUIRE(TripletEpipolarPx(truth, t.obs, nullptr, nullptr, &ab, &cb));
    worst = std::max({worst, ab, cb});
  }
  CHECK(worst < 1e-6);
  // Moving the temporal partner's pixel 8 px across its epipolar line (the line's normal in the
  // image, from two points on it) shows as about 8 px; along the line as nothing.
  Triplet t = syn.data.triplets[5];
  double ab0, cb0;
  REQUIRE(TripletEpipolarPx(truth, t.obs, nullptr, nullptr, &ab0, &cb0));
  // Points on c's epipolar line: the projections of two points on ray b at different ranges.
  const Rigid3 nav_from_b = Rigid3(t.obs[1].pose.nav_from_left_rot, t.obs[1].pose.left_in_nav) *
                            (t.obs[1].camera == 0 ? Rigid3() : rig.right_from_left.Inverse());
  const Rigid3 nav_from_c = Rigid3(t.obs[2].pose.nav_from_left_rot, t.obs[2].pose.left_in_nav) *
                            (t.obs[2].camera == 0 ? Rigid3() : rig.right_from_left.Inverse());
  const CameraModel& cam_b = t.obs[1].camera == 0 ? rig.left : rig.right;
  const CameraModel& cam_c = t.obs[2].camera == 0 ? rig.left : rig.right;
  Eigen::Vector3d ray;
  REQUIRE(cam_b.Unproject(t.obs[1].q, &ray));
  Eigen::Vector2d q1, q2;
  REQUIRE(cam_c.Project(nav_from_c.Inverse() * (nav_from_b * (ray.normalized() * 30.0)), &q1));
  REQUIRE(cam_c.Project(nav_from_c.Inverse() * (nav_from_b * (ray.normalized() * 90.0)), &q2));
  const Eigen::Vector2d along = (q2 - q1).normalized();
  const Eigen::Vector2d across(-along.y(), along.x());
  Triplet moved = t;
  moved.obs[2].q += 8.0 * across;
  double ab1, cb1;
  REQUIRE(TripletEpipolarPx(truth, moved.obs, nullptr, nullptr, &ab1, &cb1));
  CHECK(ab1 == Approx(ab0).margin(1e-9));
  CHECK(cb1 == Approx(8.0).margin(1.0));  // distortion and the angle-to-pixel scale: ~10 %
  moved = t;
  moved.obs[2].q += 3.0 * along;
  REQUIRE(TripletEpipolarPx(truth, moved.obs, nullptr, nullptr, &ab1, &cb1));
  CHECK(cb1 < 0.1);
}

TEST_CASE("Autodiff Jacobians of the residuals match central differences", "[selfcal]") {
  const StereoRig rig = TrueRig();
  SyntheticOptions so;
  so.epochs = 6;
  so.gap = 2;
  so.per_epoch = 5;
  so.pixel_noise = 0.5;
  Synthetic syn = MakeSynthetic(rig, so);
  // A moving, turning rig and non-zero time offsets, so the timing derivatives are exercised.
  for (Triplet& t : syn.data.triplets)
    for (ObsGeometry& g : t.obs) {
      g.pose.velocity = Eigen::Vector3d(4.0, -1.5, 0.3);
      g.pose.angular_velocity = Eigen::Vector3d(0.01, 0.05, -0.02);
    }
  for (int e = 0; e < so.epochs; ++e) {
    EpochPose pose;
    pose.velocity = Eigen::Vector3d(4.0, -1.5, 0.3);
    pose.angular_velocity = Eigen::Vector3d(0.01, 0.05, -0.02);
    syn.data.epoch_poses.push_back(pose);
  }
  RigState s0 = RigState::FromRig(PerturbedRig(rig));
  s0.timing[kNavDt] = 0.012;
  s0.timing[kRightDt] = 0.004;
  s0.right_warp[kVerticalSaddle] = 0.009;  // the saddle of the KITTI drives
  const int n = s0.num_intrinsics();
  // Stacked state: left (n), right (n), rotation (3), baseline direction (2), timing (2),
  // right warp (1).
  Eigen::VectorXd x(2 * n + 8);
  for (int i = 0; i < n; ++i) {
    x[i] = s0.left[i];
    x[n + i] = s0.right[i];
  }
  for (int i = 0; i < 3; ++i) x[2 * n + i] = s0.rotation[i];
  for (int i = 0; i < 2; ++i) x[2 * n + 3 + i] = s0.baseline_dir[i];
  for (int i = 0; i < 2; ++i) x[2 * n + 5 + i] = s0.timing[i];
  x[2 * n + 7] = s0.right_warp[0];
  auto unpack = [&](const Eigen::VectorXd& v) {
    RigState s = s0;
    for (int i = 0; i < n; ++i) {
      s.left[i] = v[i];
      s.right[i] = v[n + i];
    }
    for (int i = 0; i < 3; ++i) s.rotation[i] = v[2 * n + i];
    for (int i = 0; i < 2; ++i) s.baseline_dir[i] = v[2 * n + 3 + i];
    for (int i = 0; i < 2; ++i) s.timing[i] = v[2 * n + 5 + i];
    s.right_warp[0] = v[2 * n + 7];
    return s;
  };
  for (int which = 0; which < 2; ++which) {
    for (int idx = 0; idx < 6; ++idx) {
      const int t = idx * static_cast<int>(syn.data.triplets.size()) / 6;
      SreData one;
      one.triplets.push_back(syn.data.triplets[t]);
      one.stereo_matches.push_back(syn.data.stereo_matches[t]);
      one.stereo_matches[0].epoch = 0;
      one.epoch_poses.push_back(syn.data.epoch_poses[0]);
      const double inv_sigma = 0.7;
      std::unique_ptr<ceres::CostFunction> cost(
          which == 0 ? MakeSreCost(s0, one.triplets[0].obs, inv_sigma)
                     : MakeCoplanarityCost(s0, one.stereo_matches[0].ql, one.stereo_matches[0].qr,
                                           LeftFrameMotion::Of(one.epoch_poses[0]), inv_sigma));
      RigState s = s0;
      const double zero6[6] = {0, 0, 0, 0, 0, 0};  // navigation corrections of the SRE cost
      const double* params[8] = {s.left.data(), s.right.data(), s.rotation, s.baseline_dir,
                                 s.timing,      s.right_warp,   zero6,      zero6};
      std::vector<double> jl(n), jr(n), jrot(3), jb(2), jt(2), jw(1);
      double* jac[8] = {jl.data(), jr.data(), jrot.data(), jb.data(),
                        jt.data(), jw.data(), nullptr,     nullptr};
      double r = 0;
      REQUIRE(cost->Evaluate(params, &r, jac));
      const Eigen::MatrixXd num = stereocal::test::NumericJacobian(
          [&](const Eigen::VectorXd& v) {
            const RigState sv = unpack(v);
            Eigen::VectorXd out(1);
            out[0] = inv_sigma *
                     (which == 0 ? SreResiduals(one, sv)[0] : CoplanarityResiduals(one, sv)[0]);
            return out;
          },
          x, 1e-7);
      for (int i = 0; i < 2 * n + 8; ++i) {
        const double ad = i < n           ? jl[i]
                          : i < 2 * n     ? jr[i - n]
                          : i < 2 * n + 3 ? jrot[i - 2 * n]
                          : i < 2 * n + 5 ? jb[i - 2 * n - 3]
                          : i < 2 * n + 7 ? jt[i - 2 * n - 5]
                                          : jw[0];
        INFO("residual kind " << which << " triplet " << t << " parameter " << i);
        CHECK(ad == Approx(num(0, i)).margin(1e-6 * (1 + std::abs(num(0, i)))).epsilon(1e-4));
      }
      // The timing derivatives are not trivially zero (the rig moves).
      if (which == 0) CHECK(std::abs(jt[kNavDt]) + std::abs(jt[kRightDt]) > 0);
      if (which == 1) CHECK(std::abs(jt[kRightDt]) > 0);
      CHECK(std::abs(jw[0]) > 0);  // every residual has a right pixel
    }
  }
}

TEST_CASE("A planted right vertical saddle is recovered, and biases the roll when held",
          "[selfcal]") {
  // The saddle of the KITTI drives (docs/real-data.md): c = 0.009 moves the right image's corners
  // by ~2 px vertically, which the lens model cannot absorb.
  SyntheticOptions so = Noisy(40);
  so.right_vertical_saddle = 0.009;
  const auto [truth, h, w] = SolveHeldAndFree(so, "default,-right.vertical_saddle", "default");
  REQUIRE(w.sigma.count("right.vertical_saddle"));  // the default set estimates it

  const double c = w.state.right_warp[kVerticalSaddle], sc = w.sigma.at("right.vertical_saddle");
  const double roll_h = (h.state.rotation[kRoll] - truth.rotation[kRoll]) * kRadToDeg;
  const double roll_w = (w.state.rotation[kRoll] - truth.rotation[kRoll]) * kRadToDeg;
  INFO("c " << c << " +- " << sc << "; roll error held " << roll_h << " deg, free " << roll_w
            << " +- " << w.sigma.at("roll") * kRadToDeg);
  CHECK(std::abs(c - 0.009) < 3 * sc);
  CHECK(sc < 0.002);  // seen by the data, not the 0.02 prior
  CHECK(std::abs(roll_w) < 3 * w.sigma.at("roll") * kRadToDeg);
  CHECK(std::abs(roll_w) < std::abs(roll_h));
  CHECK(h.state.right_warp[kVerticalSaddle] == 0);  // not free: untouched
  CheckWithinThresholds(w.state, truth);
}

TEST_CASE("A perturbed rig is recovered from noisy synthetic observations", "[selfcal]") {
  const StereoRig rig = TrueRig();
  SyntheticOptions so = Noisy(60);
  const Synthetic syn = MakeSynthetic(rig, so);
  const RigState truth = RigState::FromRig(rig);
  const RigState init = RigState::FromRig(PerturbedRig(rig));
  SreSolveOptions o = NoisyOptions(init);
  const SreSolution sol = SolveSre(syn.data, init, o, 1);
  INFO("yaw err deg " << (sol.state.rotation[kYaw] - truth.rotation[kYaw]) * kRadToDeg
                      << " pitch err deg "
                      << (sol.state.rotation[kPitch] - truth.rotation[kPitch]) * kRadToDeg
                      << " roll err deg "
                      << (sol.state.rotation[kRoll] - truth.rotation[kRoll]) * kRadToDeg
                      << " left fx " << sol.state.left[0] << " right fx " << sol.state.right[0]
                      << " left cx " << sol.state.left[2] << " right cx " << sol.state.right[2]);
  CheckWithinThresholds(sol.state, truth);
  // Closer to truth than the perturbed reference on relative yaw (it found the change).
  CHECK(std::abs(sol.state.rotation[kYaw] - truth.rotation[kYaw]) <
        std::abs(init.rotation[kYaw] - truth.rotation[kYaw]));
  // Sigmas exist and the truth is within 3 sigma on the rotation.
  REQUIRE(sol.sigma.count("yaw"));
  CHECK(std::abs(sol.state.rotation[kYaw] - truth.rotation[kYaw]) < 3 * sol.sigma.at("yaw") + 1e-6);
  CHECK(sol.inliers[0] > 0.9 * sol.used[0]);
  CHECK(!sol.weakest.empty());
  CHECK(sol.sre_after.rms_raw < sol.sre_before.rms_raw);
}

TEST_CASE("20 percent outlier triplets do not break the thresholds", "[selfcal]") {
  const StereoRig rig = TrueRig();
  SyntheticOptions so = Noisy(90);
  so.outlier_fraction = 0.2;
  so.seed = 7;
  const Synthetic syn = MakeSynthetic(rig, so);
  const RigState truth = RigState::FromRig(rig);
  const RigState init = RigState::FromRig(PerturbedRig(rig));
  SreSolveOptions o = NoisyOptions(init);
  const SreSolution sol = SolveSre(syn.data, init, o, 1);
  INFO("yaw err deg " << (sol.state.rotation[kYaw] - truth.rotation[kYaw]) * kRadToDeg
                      << " pitch err deg "
                      << (sol.state.rotation[kPitch] - truth.rotation[kPitch]) * kRadToDeg
                      << " left fx " << sol.state.left[0]);
  // The same landmarks and noise without the outliers (synthetic.h draws the outliers from a
  // second generator): the robust solve must land where the clean one does, well inside the
  // reported 1-sigma, and within the self-calibration targets.
  SyntheticOptions clean_options = so;
  clean_options.outlier_fraction = 0;
  const SreSolution clean = SolveSre(MakeSynthetic(rig, clean_options).data, init, o, 1);
  CheckWithinThresholds(sol.state, truth);
  CheckWithinThresholds(clean.state, truth);
  double worst = 0;
  std::string worst_name;
  for (const ParamRef& p : AllParams(truth.lens)) {
    const auto it = sol.sigma.find(p.name);
    if (it == sol.sigma.end() || !(it->second > 0)) continue;
    const double k = std::abs(GetParam(sol.state, p) - GetParam(clean.state, p)) / it->second;
    if (k > worst) {
      worst = k;
      worst_name = p.name;
    }
  }
  INFO("largest outlier-induced shift: " << worst << " sigma (" << worst_name << ")");
  CHECK(worst < 0.5);
  // Without the robust loss and the triplets' epipolar gate the same data break at least one
  // threshold (the test can fail).
  SreSolveOptions plain = o;
  plain.robust = RobustLoss::Parse("none");
  plain.epipolar_gate = false;
  // Without the holds too: holding what the broken solve cannot support pulls it back towards
  // the prior (yaw 0.062 -> 0.0014 deg), which would hide what the loss and the gate do.
  plain.hold_unsupported = false;
  bool broke = false;
  try {
    const SreSolution bad = SolveSre(syn.data, init, plain, 1);
    broke = std::abs(bad.state.rotation[kYaw] - truth.rotation[kYaw]) * kRadToDeg > 0.01 ||
            std::abs(bad.state.rotation[kRoll] - truth.rotation[kRoll]) * kRadToDeg > 0.02 ||
            std::abs(bad.state.left[2] - truth.left[2]) > 3 ||
            std::abs(bad.state.right[2] - truth.right[2]) > 3 ||
            std::abs(bad.state.left[0] / truth.left[0] - 1) > 0.002 ||
            std::abs(bad.state.rotation[kPitch] - truth.rotation[kPitch]) * kRadToDeg > 0.02;
  } catch (const SolveFailure&) {
    broke = true;
  }
  CHECK(broke);
}

TEST_CASE("Too few triplets in a constellation is an error naming it", "[selfcal]") {
  const StereoRig rig = TrueRig();
  const Synthetic syn = MakeSynthetic(rig, NoiseFree(8, 2, 20));
  // Keep only 5 SRE2 triplets.
  SreData d;
  int sre2 = 0;
  for (size_t i = 0; i < syn.data.triplets.size(); ++i) {
    if (syn.data.triplets[i].constellation == Constellation::kSre2 && ++sre2 > 5) continue;
    d.triplets.push_back(syn.data.triplets[i]);
  }
  const RigState init = RigState::FromRig(rig);
  const SreSolveOptions o = DefaultOptions(init);
  try {
    SolveSre(d, init, o, 1);
    FAIL("no error");
  } catch (const RuntimeFailure& e) {
    CHECK(std::string(e.what()).find("sre2") != std::string::npos);
  }
  SreSolveOptions none = o;
  none.free_params.clear();
  CHECK_THROWS_AS(SolveSre(syn.data, init, none, 1), InputError);
}

TEST_CASE("Incremental mode converges epoch by epoch", "[selfcal]") {
  const StereoRig rig = TrueRig();
  SyntheticOptions so;
  so.epochs = 14;
  so.gap = 4;
  so.per_epoch = 60;
  so.pixel_noise = 0.3;
  const Synthetic syn = MakeSynthetic(rig, so);
  const RigState truth = RigState::FromRig(rig);
  const RigState init = RigState::FromRig(PerturbedRig(rig));
  SreSolveOptions o = DefaultOptions(init);
  o.pixel_sigma = 0.3;
  std::vector<EpochEstimate> per_epoch;
  const SreSolution sol = SolveSreIncremental(
      syn.data, init, o, [&](const EpochEstimate& e) { per_epoch.push_back(e); }, 1);
  CHECK(per_epoch.size() == 10);
  for (size_t i = 1; i < per_epoch.size(); ++i)
    CHECK(per_epoch[i].num_triplets > per_epoch[i - 1].num_triplets);
  CHECK(std::abs(sol.state.rotation[kYaw] - truth.rotation[kYaw]) * kRadToDeg < 0.02);
}

TEST_CASE("A right camera delay is recovered with right_dt free, and biases the scale when held",
          "[selfcal]") {
  // 1.5 m/s sideways (along the baseline): a 10 ms delay puts the right camera 15 mm further out
  // than the rig says, so the stereo pairs triangulate with the wrong baseline.
  SyntheticOptions so = Noisy(40);
  so.right_delay_s = 0.010;
  // The saddle held in both: with it free as well, the held delay's fx bias shrinks to +0.015 %
  // and the free one's grows to +0.08 % (docs/selfcal.md), which would not test the delay.
  const auto [truth, h, w] = SolveHeldAndFree(so, "default,-right.vertical_saddle",
                                              "default,-right.vertical_saddle,right_dt");
  const double dt = w.state.timing[kRightDt];
  INFO("right_dt " << dt << " +- " << w.sigma.at("right_dt") << " s; left fx error held "
                   << 100 * (h.state.left[0] / truth.left[0] - 1) << " %, free "
                   << 100 * (w.state.left[0] / truth.left[0] - 1) << " %");
  CHECK(std::abs(dt - 0.010) < 3 * w.sigma.at("right_dt"));
  CHECK(w.sigma.at("right_dt") < 0.003);  // seen by the data, not the 20 ms prior
  CHECK(w.state.timing[kNavDt] == 0);     // not free: untouched
  // Held at 0 the delay leaks into the focal scale; estimated, it does not.
  CHECK(std::abs(w.state.left[0] / truth.left[0] - 1) <
        std::abs(h.state.left[0] / truth.left[0] - 1));
  CheckWithinThresholds(w.state, truth);
}
