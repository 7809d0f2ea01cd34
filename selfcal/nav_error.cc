#include "selfcal/nav_error.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/navigation.h"
#include "selfcal/sre_cost.h"

namespace stereocal::selfcal {

NavErrorModel NavErrorModel::FromNav(const NavTrack& nav) {
  NavErrorModel m;
  std::array<std::vector<double>, 3> v;
  for (const NavSample& s : nav.samples()) {
    v[0].push_back(s.std_north);
    v[1].push_back(s.std_east);
    v[2].push_back(s.std_down);
  }
  bool any = false;
  std::array<double, 3> med{};
  for (int i = 0; i < 3; ++i) {
    if (v[i].empty()) return m;
    std::nth_element(v[i].begin(), v[i].begin() + v[i].size() / 2, v[i].end());
    med[i] = v[i][v[i].size() / 2];
    any = any || med[i] > 0;
  }
  if (!any) return m;
  // A zero axis would make its correction exact; 1 mm keeps the chain well conditioned.
  for (int i = 0; i < 3; ++i) m.position_sigma_m[i] = std::max(med[i], 1e-3);
  m.source = "nav0 std columns";
  return m;
}

void NavErrorModel::Apply(const std::string& kv) {
  const std::string what = "--nav-error '" + kv + "': ";
  const size_t eq = kv.find('=');
  if (eq == std::string::npos) throw InputError(what + "expected KEY=VALUE[,VALUE,VALUE]");
  const std::string key = kv.substr(0, eq);
  std::vector<double> values;
  std::stringstream in(kv.substr(eq + 1));
  for (std::string item; std::getline(in, item, ',');) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v) || !(v > 0))
      throw InputError(what + "'" + item + "' is not a positive number");
    values.push_back(v);
  }
  auto axes = [&](std::array<double, 3>* out) {
    if (values.size() == 1) values.assign(3, values[0]);
    if (values.size() != 3) throw InputError(what + key + " takes one value or three (N,E,D)");
    std::copy(values.begin(), values.end(), out->begin());
  };
  auto one = [&](double* out) {
    if (values.size() != 1) throw InputError(what + key + " takes one value");
    *out = values[0];
  };
  if (key == "position_sigma_m") {
    axes(&position_sigma_m);
  } else if (key == "attitude_sigma_deg") {
    axes(&attitude_sigma_deg);
  } else if (key == "position_tau_s") {
    one(&position_tau_s);
  } else if (key == "attitude_tau_s") {
    one(&attitude_tau_s);
  } else {
    throw InputError(what + "unknown key '" + key +
                     "' (position_sigma_m, position_tau_s, attitude_sigma_deg, attitude_tau_s)");
  }
  if (source.find("--nav-error") == std::string::npos) source += " and --nav-error";
}

double NavErrorModel::Sigma(int i) const {
  return i < 3 ? attitude_sigma_deg[i] * M_PI / 180.0 : position_sigma_m[i - 3];
}
double NavErrorModel::Tau(int i) const { return i < 3 ? attitude_tau_s : position_tau_s; }

std::string NavErrorModel::ToString() const {
  std::ostringstream s;
  s << "position sigma N/E/D " << position_sigma_m[0] << "/" << position_sigma_m[1] << "/"
    << position_sigma_m[2] << " m, tau " << position_tau_s << " s; attitude sigma "
    << attitude_sigma_deg[0] << "/" << attitude_sigma_deg[1] << "/" << attitude_sigma_deg[2]
    << " deg, tau " << attitude_tau_s << " s (" << source << ")";
  return s.str();
}

ceres::CostFunction* MakeNavStartPrior(const NavErrorModel& m) {
  std::vector<double> sigma(6);
  for (int i = 0; i < 6; ++i) sigma[i] = m.Sigma(i);
  return new PriorCost(6, {0, 1, 2, 3, 4, 5}, {0, 0, 0, 0, 0, 0}, sigma);
}

namespace {

struct StepCost {
  std::array<double, 6> a, w;  // decay and 1 / innovation sigma
  template <typename T>
  bool operator()(const T* prev, const T* next, T* r) const {
    for (int i = 0; i < 6; ++i) r[i] = (next[i] - a[i] * prev[i]) * w[i];
    return true;
  }
};

}  // namespace

ceres::CostFunction* MakeNavStepPrior(const NavErrorModel& m, double dt_s) {
  StepCost c;
  for (int i = 0; i < 6; ++i) {
    c.a[i] = std::exp(-std::max(dt_s, 0.0) / m.Tau(i));
    // dt -> 0 makes the step exact: floor the innovation at 1e-6 of the stationary sigma.
    c.w[i] = 1.0 / (m.Sigma(i) * std::max(1e-6, std::sqrt(1.0 - c.a[i] * c.a[i])));
  }
  return new ceres::AutoDiffCostFunction<StepCost, 6, 6, 6>(new StepCost(c));
}

}  // namespace stereocal::selfcal
