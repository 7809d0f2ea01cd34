// The navigation error model of the SRE solve (selfcal/nav_error.h) against a Monte Carlo of the
// simulator's error generator (sim/nav_noise.h, independent code), and the nav-aware 1-sigma of
// the common focal scale against a Monte Carlo of synthetic sessions with a Gauss-Markov error.
#include "selfcal/nav_error.h"

#include <ceres/ceres.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sim/nav_noise.h"
#include "tests/selfcal/synthetic.h"

using namespace stereocal;
using namespace stereocal::selfcal;
using namespace stereocal::selfcal::test;

TEST_CASE("The Gauss-Markov navigation prior has the covariance of the simulator's error process",
          "[selfcal][nav]") {
  NavErrorModel m;
  m.position_sigma_m = {0.4, 0.3, 0.8};
  m.position_tau_s = 60;
  m.attitude_sigma_deg = {0.02, 0.02, 0.05};
  m.attitude_tau_s = 100;
  const std::vector<double> t = {0, 1, 2, 4, 5, 9, 10, 25, 26, 30};  // irregular, with gaps
  const int n = static_cast<int>(t.size());
  // The chain as the solve builds it; its covariance from Ceres (inverse of J^T J).
  std::vector<std::array<double, 6>> c(n, std::array<double, 6>{0, 0, 0, 0, 0, 0});
  ceres::Problem P;
  P.AddResidualBlock(MakeNavStartPrior(m), nullptr, c[0].data());
  for (int k = 1; k < n; ++k)
    P.AddResidualBlock(MakeNavStepPrior(m, t[k] - t[k - 1]), nullptr, c[k - 1].data(), c[k].data());
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (int a = 0; a < n; ++a)
    for (int b = a; b < n; ++b) pairs.push_back({c[a].data(), c[b].data()});
  REQUIRE(cov.Compute(pairs, &P));
  // Monte Carlo of sim::ErrorGenerator (gm only), position and attitude processes.
  sim::ErrorModel pos, att;
  pos.gm_sigma = Eigen::Vector3d(0.4, 0.3, 0.8);
  pos.gm_tau_s = 60;
  att.gm_sigma = Eigen::Vector3d(0.02, 0.02, 0.05) * M_PI / 180;
  att.gm_tau_s = 100;
  const int draws = 20000;
  Eigen::MatrixXd mc = Eigen::MatrixXd::Zero(6 * n, 6 * n);
  for (int d = 0; d < draws; ++d) {
    sim::ErrorGenerator gp(pos, 1000 + d), ga(att, 500000 + d);
    Eigen::VectorXd e(6 * n);
    for (int k = 0; k < n; ++k) {
      const double dt = k == 0 ? 0 : t[k] - t[k - 1];
      e.segment<3>(6 * k) = ga.Next(dt);
      e.segment<3>(6 * k + 3) = gp.Next(dt);
    }
    mc += e * e.transpose();
  }
  mc /= draws;
  // Increments over 4 s (what a triplet sees) and the covariance entries themselves.
  for (int a = 0; a < n; ++a) {
    for (int b = a; b < n; ++b) {
      double block[36];
      REQUIRE(cov.GetCovarianceBlock(c[a].data(), c[b].data(), block));
      for (int i = 0; i < 6; ++i) {
        const double s2 = m.Sigma(i) * m.Sigma(i);
        // MC standard error of a covariance estimate ~ sigma^2 sqrt(2 / draws) = 0.01 sigma^2.
        CHECK(block[6 * i + i] == Approx(mc(6 * a + i, 6 * b + i)).margin(0.04 * s2));
      }
    }
  }
  // The relative error over 4 s between epochs 2 and 4 (t = 2, 5 s -> 3 s; 4 and 6 -> 5 s).
  double b00[36], b11[36], b01[36];
  REQUIRE(cov.GetCovarianceBlock(c[2].data(), c[2].data(), b00));
  REQUIRE(cov.GetCovarianceBlock(c[4].data(), c[4].data(), b11));
  REQUIRE(cov.GetCovarianceBlock(c[2].data(), c[4].data(), b01));
  for (int i = 3; i < 6; ++i) {
    const double var_rel = b00[7 * i] + b11[7 * i] - 2 * b01[7 * i];
    const double mc_rel = mc(12 + i, 12 + i) + mc(24 + i, 24 + i) - 2 * mc(12 + i, 24 + i);
    CHECK(var_rel == Approx(mc_rel).epsilon(0.1));
  }
}

namespace {

// Mean log focal error over the four focal lengths and its 1-sigma from the solve's covariance.
void CommonScale(const SreSolution& sol, const RigState& truth, double* err, double* sigma) {
  const std::vector<std::pair<std::string, double>> f = {{"left.fx", truth.left[0]},
                                                         {"left.fy", truth.left[1]},
                                                         {"right.fx", truth.right[0]},
                                                         {"right.fy", truth.right[1]}};
  Eigen::VectorXd g = Eigen::VectorXd::Zero(static_cast<int>(sol.free_params.size()));
  *err = 0;
  for (const auto& [name, value] : f) {
    const auto ref = FindParam(sol.state.lens, name);
    *err += 0.25 * std::log(GetParam(sol.state, *ref) / value);
    for (size_t i = 0; i < sol.free_params.size(); ++i)
      if (sol.free_params[i] == name) g[static_cast<int>(i)] = 0.25 / value;
  }
  *sigma = std::sqrt(g.dot(sol.covariance * g));
}

}  // namespace

TEST_CASE("With a Gauss-Markov navigation error the focal scale's 1-sigma covers its error",
          "[selfcal][nav]") {
  const StereoRig rig = TrueRig();
  const RigState truth = RigState::FromRig(rig);
  // A Monte Carlo of the model the solve assumes: per run a prior mean drawn around the truth
  // with the prior sigmas, a Gauss-Markov navigation error and pixel noise; the reported 1-sigma
  // of the common focal scale must match the spread of its error (normalised RMS 1).
  const int runs = 10;
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0, 1);
  std::vector<double> z, err;
  for (int r = 0; r < runs; ++r) {
    SyntheticOptions so;
    so.epochs = 24;
    so.gap = 4;
    so.per_epoch = 20;
    so.pixel_noise = 0.3;
    so.nav_position_noise = 0.01;
    so.nav_attitude_noise_deg = 0.003;
    so.nav_gm_position_sigma = 0.5;
    so.nav_gm_tau_s = 30;
    so.seed = 11 + r;
    const Synthetic syn = MakeSynthetic(rig, so);
    SreSolveOptions o;
    o.free_params = ParseFreeParams(truth.lens, "default");
    RigState prior = truth;
    for (const std::string& n : o.free_params) {
      o.prior.sigma[n] = DefaultDriftSigma(n, truth);
      const ParamRef p = *FindParam(truth.lens, n);
      SetParam(&prior, p, GetParam(truth, p) + o.prior.sigma[n] * gauss(rng));
    }
    o.prior.mean = prior;
    o.pixel_sigma = 0.3;
    o.motion_sigma = 0.015;
    o.hold_unsupported = false;
    o.nav_prior = NavPriorForm::kGaussMarkov;
    o.nav_error.position_sigma_m = {0.5, 0.5, 0.5};
    o.nav_error.position_tau_s = 30;
    o.nav_error.attitude_sigma_deg = {0.005, 0.005, 0.005};
    const SreSolution sol = SolveSre(syn.data, prior, o, 1);
    double e, s;
    CommonScale(sol, truth, &e, &s);
    z.push_back(e / s);
    err.push_back(e);
  }
  auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / v.size());
  };
  INFO("rms error " << rms(err) << ", rms error / sigma " << rms(z));
  // 10 runs: the normalised RMS is within about +-25 % of 1 for a correct sigma.
  CHECK(rms(z) < 1.5);
  CHECK(rms(z) > 0.5);
  for (double v : z) CHECK(std::abs(v) < 3.0);
}

TEST_CASE("The navigation error model takes nav-error overrides key by key", "[selfcal][nav]") {
  NavErrorModel m;
  m.Apply("attitude_sigma_deg=0.01,0.02,0.03");
  m.Apply("position_sigma_m=0.05");
  m.Apply("attitude_tau_s=300");
  CHECK(m.attitude_sigma_deg == std::array<double, 3>{0.01, 0.02, 0.03});
  CHECK(m.position_sigma_m == std::array<double, 3>{0.05, 0.05, 0.05});
  CHECK(m.attitude_tau_s == 300);
  CHECK(m.position_tau_s == 60);  // untouched
  CHECK(m.Sigma(2) == Approx(0.03 * M_PI / 180));
  CHECK(m.Tau(0) == 300);
  CHECK(m.ToString().find("--nav-error") != std::string::npos);
  for (const char* bad :
       {"attitude_sigma_deg", "attitude_sigma_deg=", "position_tau_s=-1", "position_tau_s=nan",
        "position_sigma_m=1,2", "attitude_tau_s=1x", "yaw_sigma=1"})
    CHECK_THROWS_AS(m.Apply(bad), InputError);
}
