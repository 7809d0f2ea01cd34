// Navigation error model (docs/simulator-notes.md): a first-order Gauss-Markov process per axis
//   e[k+1] = a e[k] + sqrt(1 - a^2) sigma w[k],  a = exp(-dt / tau),  w ~ N(0, 1),
// started from its stationary distribution N(0, sigma^2), so the error is slowly varying with
// std sigma and correlation time tau, plus independent white noise. Relative motion between
// nearby epochs is then accurate while the absolute position is not, as with real GNSS.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "core/rigid3.h"
#include "sim/scenario.h"

namespace stereocal::sim {

class ErrorGenerator {
 public:
  ErrorGenerator(const ErrorModel& model, uint64_t seed);
  // Error at the next epoch, `dt_s` after the previous one (the first call returns the initial
  // stationary draw regardless of dt). `gm_part` receives the correlated part when non-null.
  Eigen::Vector3d Next(double dt_s, Eigen::Vector3d* gm_part = nullptr);

 private:
  ErrorModel model_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d gm_ = Eigen::Vector3d::Zero();
  bool started_ = false;
};

// The systematic navigation errors of NavSystematics on a sequence of true poses (increasing
// times). Each random part has its own stream, so that switching one on changes no other draw;
// with every key 0 the true pose comes back unchanged, bit for bit.
class NavSystematicError {
 public:
  // `first_nav_from_body` at `t0_s`: the start the scales and the drift are counted from.
  NavSystematicError(const NavSystematics& model, uint64_t step_seed, uint64_t stamp_seed,
                     const Rigid3& first_nav_from_body, double t0_s);
  // The reported pose for the true `nav_from_body` at `t_s`.
  Rigid3 Apply(double t_s, const Rigid3& nav_from_body);
  // The next stamp's error (seconds), uniform in +-timestamp_jitter_ms.
  double NextStampJitterS();

 private:
  NavSystematics model_;
  Rigid3 first_;
  double t0_s_;
  std::mt19937_64 step_rng_, stamp_rng_;
  double next_step_s_;
  Eigen::Vector3d step_sum_m_ = Eigen::Vector3d::Zero();
};

// `count` draws uniform in [-half_width, +half_width] from `seed` (empty when half_width is 0):
// the per-frame jitters of TimingSpec.
std::vector<double> UniformJitter(int count, double half_width, uint64_t seed);

}  // namespace stereocal::sim
