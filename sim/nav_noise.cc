#include "sim/nav_noise.h"

#include <cmath>
#include <vector>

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

namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

NavSystematicError::NavSystematicError(const NavSystematics& model, uint64_t step_seed,
                                       uint64_t stamp_seed, const Rigid3& first_nav_from_body,
                                       double t0_s)
    : model_(model),
      first_(first_nav_from_body),
      t0_s_(t0_s),
      step_rng_(step_seed),
      stamp_rng_(stamp_seed),
      next_step_s_(INFINITY) {
  if (model_.step_rate_hz > 0)
    next_step_s_ = t0_s_ + std::exponential_distribution<double>(model_.step_rate_hz)(step_rng_);
}

Rigid3 NavSystematicError::Apply(double t_s, const Rigid3& nav_from_body) {
  Rigid3 r = nav_from_body;
  if (model_.position_scale != 0)
    r.translation = first_.translation +
                    (1 + model_.position_scale) * (nav_from_body.translation - first_.translation);
  std::normal_distribution<double> normal(0.0, 1.0);
  while (t_s >= next_step_s_) {
    for (int i = 0; i < 3; ++i) step_sum_m_[i] += model_.step_sigma_m[i] * normal(step_rng_);
    next_step_s_ += std::exponential_distribution<double>(model_.step_rate_hz)(step_rng_);
  }
  if (model_.step_rate_hz > 0) r.translation += step_sum_m_;
  if (model_.attitude_increment_scale != 0) {
    const Eigen::Vector3d inc =
        RotationVectorFromQuaternion(first_.rotation.conjugate() * nav_from_body.rotation);
    r.rotation =
        first_.rotation * QuaternionFromRotationVector((1 + model_.attitude_increment_scale) * inc);
  }
  if (model_.heading_drift_deg_per_s != 0) {
    // Heading is about the NED down axis: Rz(d) on the left adds d to the yaw of Rz Ry Rx.
    const double d = model_.heading_drift_deg_per_s * kDeg * (t_s - t0_s_);
    r.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(d, Eigen::Vector3d::UnitZ())) * r.rotation;
  }
  return r;
}

double NavSystematicError::NextStampJitterS() {
  if (model_.timestamp_jitter_ms == 0) return 0;
  const double j = 1e-3 * model_.timestamp_jitter_ms;
  return std::uniform_real_distribution<double>(-j, j)(stamp_rng_);
}

std::vector<double> UniformJitter(int count, double half_width, uint64_t seed) {
  std::vector<double> v;
  if (half_width == 0) return v;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-half_width, half_width);
  for (int i = 0; i < count; ++i) v.push_back(u(rng));
  return v;
}

}  // namespace stereocal::sim
