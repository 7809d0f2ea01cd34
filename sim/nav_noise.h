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

}  // namespace stereocal::sim
