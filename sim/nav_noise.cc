#include "sim/nav_noise.h"

#include <cmath>

namespace stereocal::sim {

ErrorGenerator::ErrorGenerator(const ErrorModel& model, uint64_t seed)
    : model_(model), rng_(seed) {}

Eigen::Vector3d ErrorGenerator::Next(double dt_s, Eigen::Vector3d* gm_part) {
  if (!started_) {
    for (int i = 0; i < 3; ++i) gm_[i] = model_.gm_sigma[i] * normal_(rng_);
    started_ = true;
  } else {
    const double a = std::exp(-dt_s / model_.gm_tau_s);
    const double b = std::sqrt(std::max(0.0, 1.0 - a * a));
    for (int i = 0; i < 3; ++i) gm_[i] = a * gm_[i] + b * model_.gm_sigma[i] * normal_(rng_);
  }
  if (gm_part) *gm_part = gm_;
  Eigen::Vector3d e = gm_;
  for (int i = 0; i < 3; ++i) e[i] += model_.white[i] * normal_(rng_);
  return e;
}

}  // namespace stereocal::sim
