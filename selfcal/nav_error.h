// Navigation error model of the SRE solve: the own-ship GNSS/INS error as a first-order
// Gauss-Markov process per axis (position north/east/down in metres, attitude about north/east/
// down in degrees), the process the navigation filters' errors follow: correlated over tens of
// seconds, so the relative motion between two epochs is off by the same amount for every triplet
// of that epoch pair and by nearly the same for the neighbouring pairs. Per-epoch corrections
// estimated with this process as their prior (NavPriorCost chain) let the solve attribute such an
// error to the navigation rather than to the focal scale, and put it into the reported sigmas.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace ceres {
class CostFunction;
}
namespace stereocal {
class NavTrack;
}

namespace stereocal::selfcal {

struct NavErrorModel {
  // Documented defaults (docs/selfcal.md): a marine GNSS/INS without RTK.
  std::array<double, 3> position_sigma_m = {0.4, 0.3, 0.8};
  double position_tau_s = 60;
  std::array<double, 3> attitude_sigma_deg = {0.02, 0.02, 0.05};
  double attitude_tau_s = 100;
  std::string source = "default";  // "nav0 std columns" when read from the navigation file

  // Position sigmas from nav0's std_north/east/down (median over the samples; the file states no
  // correlation time, so the taus stay at the defaults); the defaults where the columns are all 0.
  static NavErrorModel FromNav(const NavTrack& nav);
  // One `--nav-error KEY=VALUES` override, for what nav0 does not state (an INS data sheet's
  // figures): position_sigma_m, attitude_sigma_deg (one value for all three axes or three,
  // N/E/D), position_tau_s, attitude_tau_s; every value finite and > 0. Throws InputError
  // naming the option and the problem.
  void Apply(const std::string& key_equals_values);
  // Stationary std and correlation time of correction coordinate i (0..2 attitude in radians
  // about north/east/down, 3..5 position in metres), the corrections' order in the solve.
  double Sigma(int i) const;
  double Tau(int i) const;
  std::string ToString() const;
};

// Prior of the first epoch's correction: c / sigma (stationary process).
ceres::CostFunction* MakeNavStartPrior(const NavErrorModel& m);
// Gauss-Markov step between consecutive epochs dt_s apart:
//   r_i = (c_next[i] - a_i c_prev[i]) / (sigma_i sqrt(1 - a_i^2)),   a_i = exp(-dt / tau_i).
// With MakeNavStartPrior this is the exact information matrix of the sampled process.
ceres::CostFunction* MakeNavStepPrior(const NavErrorModel& m, double dt_s);

}  // namespace stereocal::selfcal
