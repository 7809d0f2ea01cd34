// Consider covariance of the epipolar self-calibration (epipolar_consider.h).
#include "selfcal/epipolar_consider.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <utility>

#include "core/calibration_json.h"
#include "selfcal/epipolar_calibrator.h"
#include "selfcal/uncertainty.h"

namespace stereocal::selfcal {

namespace {

using State = std::array<double, kEpipolarStateSize>;

// Central-difference steps: small against each parameter's sigma, large against rounding.
double StepOf(const std::string& name) {
  const std::string base = name.substr(name.find('.') + 1);
  if (base == "fx" || base == "fy" || base == "cx" || base == "cy") return 1e-3;  // px
  if (name == "roll" || name == "pitch" || name == "yaw") return 1e-7;            // rad
  return 1e-6;  // distortion (unitless), ty tz (m)
}

constexpr double kRatioStep = 1e-7;

// Index of selfcal parameter `name` in `list` (reference or selfcal names) and its sign.
std::optional<std::pair<int, double>> Locate(const std::vector<std::string>& list,
                                             const std::string& name) {
  for (size_t k = 0; k < list.size(); ++k) {
    const auto [sre_name, sign] = SelfcalNameOfReference(list[k]);
    if (sre_name == name) return std::make_pair(static_cast<int>(k), sign);
  }
  return std::nullopt;
}

// The reference's covariance over `held` (signed to selfcal's conventions); its sigma alone where
// the covariance lacks a parameter or is not finite.
Eigen::MatrixXd ReferenceCovariance(const CalibrationState& st,
                                    const std::vector<std::string>& held) {
  const int n = static_cast<int>(held.size());
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  const std::vector<std::string>& cov_names = st.covariance_names ? *st.covariance_names : st.names;
  std::vector<std::optional<std::pair<int, double>>> in_cov(n), in_names(n);
  for (int i = 0; i < n; ++i) {
    in_cov[i] = Locate(cov_names, held[i]);
    in_names[i] = Locate(st.names, held[i]);
  }
  auto cov_at = [&](int a, int b) {
    if (a >= static_cast<int>(st.covariance.size()) ||
        b >= static_cast<int>(st.covariance[a].size()))
      return std::numeric_limits<double>::quiet_NaN();
    return st.covariance[a][b];
  };
  for (int i = 0; i < n; ++i) {
    const bool diag_ok = in_cov[i] && std::isfinite(cov_at(in_cov[i]->first, in_cov[i]->first));
    if (!diag_ok) {  // the sigma alone, uncorrelated
      const double s = in_names[i] && in_names[i]->first < static_cast<int>(st.sigma.size())
                           ? st.sigma[in_names[i]->first]
                           : 0.0;
      c(i, i) = std::isfinite(s) ? s * s : 0.0;
      continue;
    }
    for (int j = 0; j < n; ++j) {
      if (!in_cov[j]) continue;
      const double v = cov_at(in_cov[i]->first, in_cov[j]->first);
      if (std::isfinite(v)) c(i, j) = v * in_cov[i]->second * in_cov[j]->second;
    }
  }
  return c;
}

// Whitened residuals of the matches `which` with the rig `theta`, its free state coordinates
// replaced by those of x (NaN where a pixel does not unproject).
Eigen::VectorXd Residuals(const std::vector<StereoMatch>& m, const std::vector<int>& which,
                          const RigState& theta, const State& x, const std::vector<int>& free_index,
                          double sigma_px) {
  const StereoRig rig = theta.ToRig();
  State xf = EpipolarStateFromRig(rig);
  for (int k : free_index) xf[k] = x[k];
  const EpipolarFixed fixed = EpipolarFixedFromRig(rig);
  Eigen::VectorXd r(which.size());
  for (size_t i = 0; i < which.size(); ++i) {
    double v = std::numeric_limits<double>::quiet_NaN();
    if (!EpipolarResidualPx(fixed, rig.left, m[which[i]].ql, m[which[i]].qr, xf.data(), &v))
      v = std::numeric_limits<double>::quiet_NaN();
    r(static_cast<Eigen::Index>(i)) = v / sigma_px;
  }
  return r;
}

}  // namespace

std::vector<std::string> EpipolarHeldNames(LensModel lens, const std::vector<int>& free_index) {
  auto is_free = [&](int k) {
    return std::find(free_index.begin(), free_index.end(), k) != free_index.end();
  };
  std::vector<std::string> held;
  for (const ParamRef& p : AllParams(lens)) {
    // No time offset has a term of the coplanarity residual without motion; the saddle is not in
    // this method's residual (it cannot tell it from yaw).
    if (IsNuisanceBlock(p.block)) continue;
    if ((p.name == "roll" && is_free(kEpiRoll)) || (p.name == "pitch" && is_free(kEpiPitch)) ||
        (p.name == "yaw" && is_free(kEpiYaw)) || (p.name == "right.cx" && is_free(kEpiRightCx)) ||
        (p.name == "right.cy" && is_free(kEpiRightCy)))
      continue;
    held.push_back(p.name);
  }
  return held;
}

HeldUncertainty HeldUncertaintyFromCalibration(const CalibrationInfo& info, const RigState& mean,
                                               const std::vector<std::string>& held) {
  HeldUncertainty h;
  h.names = held;
  const int n = static_cast<int>(held.size());
  h.covariance = info.state ? ReferenceCovariance(*info.state, held) : Eigen::MatrixXd::Zero(n, n);
  // Drift at sea (see the header): each camera's focal lengths as one common relative scale,
  // the principal points and held rotation angles independently; distortion and the baseline
  // direction none.
  for (int i = 0; i < n; ++i) {
    const std::string& a = held[i];
    const std::string base = a.substr(a.find('.') + 1);
    const bool focal_a = base == "fx" || base == "fy";
    const bool drifts = base == "cx" || base == "cy" || a == "roll" || a == "pitch" || a == "yaw";
    if (!focal_a && !drifts) continue;
    if (!focal_a) {
      const double d = DefaultDriftSigma(a, mean);
      h.covariance(i, i) += d * d;
      continue;
    }
    const std::string camera = a.substr(0, a.find('.'));
    const double fa = GetParam(mean, *FindParam(mean.lens, a));
    const double rel = DefaultDriftSigma(a, mean) / fa;
    for (int j = 0; j < n; ++j) {
      const std::string& b = held[j];
      if (b != camera + ".fx" && b != camera + ".fy") continue;
      h.covariance(i, j) += rel * rel * fa * GetParam(mean, *FindParam(mean.lens, b));
    }
  }
  return h;
}

Eigen::MatrixXd HeldSensitivity(const std::vector<StereoMatch>& matches,
                                const std::vector<int>& which, const StereoRig& initial,
                                const State& x, const std::vector<int>& free_index,
                                const std::vector<std::string>& held, double sigma_px,
                                const Eigen::MatrixXd& prior_information) {
  const RigState theta0 = RigState::FromRig(initial);
  const int m = static_cast<int>(which.size()), nf = static_cast<int>(free_index.size()),
            nh = static_cast<int>(held.size());
  Eigen::MatrixXd jx(m, nf), jh(m, nh);
  for (int c = 0; c < nf; ++c) {
    const int k = free_index[c];
    const double step = k == kEpiFocalRatio ? kRatioStep : StepOf(EpipolarParamNames()[k]);
    State xp = x, xm = x;
    xp[k] += step;
    xm[k] -= step;
    jx.col(c) = (Residuals(matches, which, theta0, xp, free_index, sigma_px) -
                 Residuals(matches, which, theta0, xm, free_index, sigma_px)) /
                (2 * step);
  }
  for (int c = 0; c < nh; ++c) {
    const ParamRef p = *FindParam(theta0.lens, held[c]);
    const double step = StepOf(held[c]);
    RigState tp = theta0, tm = theta0;
    SetParam(&tp, p, GetParam(theta0, p) + step);
    SetParam(&tm, p, GetParam(theta0, p) - step);
    jh.col(c) = (Residuals(matches, which, tp, x, free_index, sigma_px) -
                 Residuals(matches, which, tm, x, free_index, sigma_px)) /
                (2 * step);
  }
  // Rows where any evaluation left the lens model's domain carry no information.
  for (int r = 0; r < m; ++r) {
    if (jx.row(r).allFinite() && jh.row(r).allFinite()) continue;
    jx.row(r).setZero();
    jh.row(r).setZero();
  }
  return ConsiderSensitivity(jx, jh, prior_information);
}

}  // namespace stereocal::selfcal
