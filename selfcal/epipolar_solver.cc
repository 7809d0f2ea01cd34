// Solver side of the epipolar self-calibration (epipolar_calibrator.h): costs, the robust Ceres
// solve with a Gaussian prior, covariance and observability, and the per-epoch filter.
#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/timer.h"
#include "selfcal/epipolar_calibrator.h"
#include "selfcal/estimator.h"
#include "selfcal/uncertainty.h"

namespace stereocal::selfcal {

namespace {

bool LeftRay(const CameraModel& left, const Eigen::Vector2d& ql, Eigen::Vector3d* vl) {
  Eigen::Vector3d v;
  if (!left.Unproject(ql, &v)) return false;
  *vl = v.normalized();
  return true;
}

}  // namespace

ceres::CostFunction* MakeEpipolarCost(const EpipolarFixed& fixed, const CameraModel& left,
                                      const Eigen::Vector2d& ql, const Eigen::Vector2d& qr,
                                      double inv_sigma) {
  Eigen::Vector3d vl;
  if (!LeftRay(left, ql, &vl)) return nullptr;
  return VisitLensModel(left.lens, [&](auto model) -> ceres::CostFunction* {
    using Cost = EpipolarCost<decltype(model)>;
    return new ceres::AutoDiffCostFunction<Cost, 1, kEpipolarStateSize>(
        new Cost(fixed, vl, qr, inv_sigma));
  });
}

bool EpipolarResidualPx(const EpipolarFixed& fixed, const CameraModel& left,
                        const Eigen::Vector2d& ql, const Eigen::Vector2d& qr, const double* x,
                        double* r) {
  Eigen::Vector3d vl;
  if (!LeftRay(left, ql, &vl)) return false;
  const double q[2] = {qr.x(), qr.y()};
  return VisitLensModel(
      left.lens, [&](auto model) { return EpipolarResidual<decltype(model)>(fixed, vl, q, x, r); });
}

const std::vector<std::string>& EpipolarParamNames() {
  static const std::vector<std::string> names = {"roll",     "pitch",   "yaw", "right.focal_ratio",
                                                 "right.cx", "right.cy"};
  return names;
}

std::vector<std::string> ParseEpipolarFree(const std::string& spec) {
  FreeCoordinates c;
  c.method = "epipolar";
  c.names = c.all = EpipolarParamNames();
  c.defaults = {"roll", "pitch", "yaw", "right.focal_ratio"};
  c.example =
      "default, all, rotation, right.principal_point, roll, pitch, yaw, right.focal_ratio, "
      "right.cx, right.cy";
  // The largest lens model: every camera parameter's name is known, so that one is refused as
  // not estimable rather than reported unknown.
  return ParseFree(c, LensModel::kOpenCV8, spec);
}

std::array<double, kEpipolarStateSize> EpipolarStateFromRig(const StereoRig& rig) {
  const RigState s = RigState::FromRig(rig);
  return {s.rotation[kRoll],      s.rotation[kPitch], s.rotation[kYaw],
          s.right[1] / s.left[1], s.right[2],         s.right[3]};
}

StereoRig RigFromEpipolarState(const StereoRig& initial,
                               const std::array<double, kEpipolarStateSize>& x) {
  RigState s = RigState::FromRig(initial);
  s.rotation[kRoll] = x[kEpiRoll];
  s.rotation[kPitch] = x[kEpiPitch];
  s.rotation[kYaw] = x[kEpiYaw];
  const double aspect = s.right[0] / s.right[1];
  s.right[1] = s.left[1] * x[kEpiFocalRatio];
  s.right[0] = aspect * s.right[1];
  s.right[2] = x[kEpiRightCx];
  s.right[3] = x[kEpiRightCy];
  return s.ToRig();
}

EpipolarFixed EpipolarFixedFromRig(const StereoRig& rig) {
  const RigState s = RigState::FromRig(rig);
  EpipolarFixed f;
  f.left = s.left;
  f.right = s.right;
  f.tyz[0] = s.baseline_dir[kTy];
  f.tyz[1] = s.baseline_dir[kTz];
  f.length = s.baseline_length;
  f.sign = s.baseline_sign;
  return f;
}

void EpipolarSolveOptions::Check() const {
  if (free_params.empty()) throw InputError("epipolar: no free parameter");
  for (const std::string& n : free_params) {
    const auto& all = EpipolarParamNames();
    if (std::find(all.begin(), all.end(), n) == all.end())
      throw InputError("epipolar: unknown parameter '" + n + "'");
    if (prior_enabled && !(prior_sigma.count(n) && prior_sigma.at(n) > 0))
      throw InputError("epipolar: free parameter '" + n + "' has no positive prior sigma");
  }
  if (!(pixel_sigma > 0)) throw InputError("--pixel-sigma: must be > 0");
  if (!(stages.reject_threshold > 0 && stages.inlier_threshold > 0))
    throw InputError("epipolar: bad thresholds");
  if (stages.outer_iterations < 1 || max_iterations < 1)
    throw InputError("epipolar: bad iteration counts");
  if (!(rotation_walk_deg >= 0 && focal_ratio_walk >= 0 && principal_point_walk_px >= 0))
    throw InputError("epipolar: random-walk sigmas must be >= 0");
  if (!(systematic_px >= 0 && std::isfinite(systematic_px)))
    throw InputError("--systematic-px: must be a finite number >= 0");
}

namespace {

using State = std::array<double, kEpipolarStateSize>;

// LM stopping rules: tight, as the state is small (up to 6 parameters) and extra iterations
// cost little.
constexpr double kFunctionTolerance = 1e-10;

constexpr double kParameterTolerance = 1e-12;
// The weakest direction names its second parameter when that one's component of the unit
// eigenvector is above this.
constexpr double kMinNamedComponent = 0.3;
// The filter without a prior: a vanishing initial information, so its covariance exists.
constexpr double kNoPriorInformation = 1e-12;

std::vector<int> FreeIndices(const std::vector<std::string>& free) {
  const auto& all = EpipolarParamNames();
  std::vector<int> idx;
  idx.reserve(free.size());
  for (const std::string& n : free)
    idx.push_back(static_cast<int>(std::find(all.begin(), all.end(), n) - all.begin()));
  return idx;
}

// A Gaussian prior on the free coordinates: mean and information (free x free).
struct Prior {
  bool enabled = false;
  State mean{};
  Eigen::MatrixXd information;
};

// Result of one robust solve (with outlier rejection between the outer iterations).
struct CoreResult {
  State x{};
  std::vector<int> inlier_matches;   // match indices of the last solve's inliers
  Eigen::MatrixXd data_information;  // J^T J of the inlier data residuals (whitened, free)
  Eigen::MatrixXd data_jacobian;     // J itself (inlier_matches order) and the residuals
  Eigen::VectorXd data_residuals;
  int used = 0, inliers = 0, iterations = 0;
  double chi2 = 0;  // sum of squared whitened inlier residuals
  double median_before = 0, median_after = 0, rms_after = 0;
  std::string termination;
};

std::vector<double> RawResiduals(const std::vector<StereoMatch>& m, const std::vector<int>& which,
                                 const StereoRig& initial, const EpipolarFixed& f, const State& x) {
  std::vector<double> r(which.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < which.size(); ++i)
    EpipolarResidualPx(f, initial.left, m[which[i]].ql, m[which[i]].qr, x.data(), &r[i]);
  return r;
}

// Whitened data Jacobian (tangent space: free coordinates) of `blocks` at the problem's state,
// and (when asked) their residuals, both with the robust loss applied.
Eigen::MatrixXd DataJacobian(ceres::Problem* P, const std::vector<ceres::ResidualBlockId>& blocks,
                             int num_free, Eigen::VectorXd* residuals = nullptr) {
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = blocks;
  eo.apply_loss_function = true;
  ceres::CRSMatrix crs;
  std::vector<double> r;
  P->Evaluate(eo, nullptr, residuals ? &r : nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, num_free);
  for (int row = 0; row < crs.num_rows; ++row)
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J(row, crs.cols[k]) = crs.values[k];
  if (residuals)
    *residuals = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
  return J;
}

// Median |residual| (px) of the matches `which` at x, over those with a residual.
double MedianAbsResidual(const std::vector<StereoMatch>& m, const std::vector<int>& which,
                         const StereoRig& initial, const EpipolarFixed& f, const State& x) {
  std::vector<double> r = RawResiduals(m, which, initial, f, x);
  for (double& v : r) v = std::abs(v);
  r.erase(std::remove_if(r.begin(), r.end(), [](double v) { return !std::isfinite(v); }), r.end());
  return UpperMedian(r);
}

// One robust problem over the matches `use` (those whose left pixel unprojects) with the prior.
struct CoreProblem {
  std::unique_ptr<ceres::Problem> problem = std::make_unique<ceres::Problem>();
  std::vector<ceres::ResidualBlockId> ids;
  std::vector<int> used;  // match index of each residual block
};

CoreProblem BuildCoreProblem(const std::vector<StereoMatch>& m, const std::vector<int>& use,
                             const StereoRig& initial, const EpipolarFixed& fixed, double sigma,
                             const Prior& prior, const std::vector<int>& free_idx,
                             const EpipolarSolveOptions& o, State* x) {
  CoreProblem cp;
  ceres::Problem& P = *cp.problem;
  // The problem owns the loss only once a residual block uses it; until then this does (the
  // too-few-matches error below would otherwise leak it).
  std::unique_ptr<ceres::LossFunction> loss_owner(MakeLoss(o.robust));
  ceres::LossFunction* loss = loss_owner.get();
  for (int i : use) {
    ceres::CostFunction* c = MakeEpipolarCost(fixed, initial.left, m[i].ql, m[i].qr, 1 / sigma);
    if (!c) continue;
    cp.ids.push_back(P.AddResidualBlock(c, loss, x->data()));
    cp.used.push_back(i);
  }
  if (!cp.ids.empty()) static_cast<void>(loss_owner.release());  // the problem owns it now
  if (static_cast<int>(cp.used.size()) < kMinEpipolarMatches)
    throw RuntimeFailure("epipolar: too few stereo matches to solve (" +
                         std::to_string(cp.used.size()) +
                         ", need >= " + std::to_string(kMinEpipolarMatches) + ")");
  HoldConstantSubset(&P, x->data(), kEpipolarStateSize, free_idx);
  if (prior.enabled) {
    // ceres::NormalPrior: |A (x - b)|^2 with A^T A the information, in the block's coordinates.
    const int nf = static_cast<int>(free_idx.size());
    const Eigen::MatrixXd L = prior.information.llt().matrixU();
    ceres::Matrix A = ceres::Matrix::Zero(nf, kEpipolarStateSize);
    for (int c = 0; c < nf; ++c) A.col(free_idx[c]) = L.col(c);
    ceres::Vector b = Eigen::Map<const Eigen::VectorXd>(prior.mean.data(), kEpipolarStateSize);
    P.AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, x->data());
  }
  return cp;
}

// LM settings of the epipolar solves: tight throughout (see kFunctionTolerance).
StageSettings EpipolarStageSettings(const EpipolarSolveOptions& o, int num_threads) {
  StageSettings st;
  st.max_iterations = o.max_iterations;
  st.num_threads = num_threads;
  st.function_tolerance = st.last_function_tolerance = kFunctionTolerance;
  st.parameter_tolerance = kParameterTolerance;
  return st;
}

// Residuals at the solution: the matches within reject_threshold (the next solve's), and the
// inliers' (inlier_threshold) residual blocks, chi2 and statistics into `res`.
std::vector<int> TallyResiduals(const std::vector<StereoMatch>& m, const CoreProblem& cp,
                                const StereoRig& initial, const EpipolarFixed& fixed, double sigma,
                                const EpipolarSolveOptions& o, CoreResult* res,
                                std::vector<ceres::ResidualBlockId>* inlier_ids) {
  const std::vector<double> r = RawResiduals(m, cp.used, initial, fixed, res->x);
  std::vector<int> keep;
  std::vector<double> abs_in;
  inlier_ids->clear();
  res->chi2 = 0;
  res->inlier_matches.clear();
  for (size_t i = 0; i < cp.used.size(); ++i) {
    const double w = std::abs(r[i]) / sigma;
    if (!std::isfinite(w)) continue;
    if (w < o.stages.reject_threshold) keep.push_back(cp.used[i]);
    if (w < o.stages.inlier_threshold) {
      inlier_ids->push_back(cp.ids[i]);
      res->inlier_matches.push_back(cp.used[i]);
      abs_in.push_back(std::abs(r[i]));
      res->chi2 += w * w;
    }
  }
  res->used = static_cast<int>(cp.used.size());
  res->inliers = static_cast<int>(inlier_ids->size());
  res->median_after = UpperMedian(abs_in);
  double ss = 0;
  for (double v : abs_in) ss += v * v;
  res->rms_after = abs_in.empty() ? 0 : std::sqrt(ss / abs_in.size());
  return keep;
}

// Robust solves from x0 over the matches `use`, the outliers of each (beyond reject_threshold)
// left out of the next; the last one's inliers give the data information.
CoreResult SolveCore(const std::vector<StereoMatch>& m, std::vector<int> use,
                     const StereoRig& initial, const State& x0, const Prior& prior,
                     const EpipolarSolveOptions& o, int num_threads) {
  const EpipolarFixed fixed = EpipolarFixedFromRig(initial);
  const std::vector<int> free_idx = FreeIndices(o.free_params);
  const double sigma = o.pixel_sigma * std::sqrt(2.0);  // vertical noise of both pixels
  CoreResult res;
  res.x = x0;
  res.median_before = MedianAbsResidual(m, use, initial, fixed, x0);
  CoreProblem cp;
  auto build = [&](int) {
    cp = BuildCoreProblem(m, use, initial, fixed, sigma, prior, free_idx, o, &res.x);
    return StageProblem{cp.problem.get(), LinearSolver::kDenseQr};
  };
  auto accept = [&](int outer, const StageOutcome& out) {
    if (!out.usable) throw RuntimeFailure("epipolar: solve failed: " + out.message);
    res.iterations += out.iterations;
    res.termination = out.termination;
    std::vector<ceres::ResidualBlockId> inlier_ids;
    use = TallyResiduals(m, cp, initial, fixed, sigma, o, &res, &inlier_ids);
    if (outer + 1 == o.stages.outer_iterations) {
      res.data_jacobian = DataJacobian(cp.problem.get(), inlier_ids,
                                       static_cast<int>(free_idx.size()), &res.data_residuals);
      res.data_information = res.data_jacobian.transpose() * res.data_jacobian;
    }
  };
  RunRobustStages(o.stages, EpipolarStageSettings(o, num_threads), build, accept);
  return res;
}

Prior DiagonalPrior(const EpipolarSolveOptions& o) {
  Prior p;
  p.enabled = o.prior_enabled;
  p.mean = o.prior_mean;
  const int nf = static_cast<int>(o.free_params.size());
  p.information = Eigen::MatrixXd::Zero(nf, nf);
  if (p.enabled)
    for (int i = 0; i < nf; ++i)
      p.information(i, i) = 1 / std::pow(o.prior_sigma.at(o.free_params[i]), 2);
  return p;
}

// Posterior covariance, data-only sigmas and the weakest direction of the data.
void Report(const CoreResult& c, const Prior& prior, const EpipolarSolveOptions& o,
            EpipolarSolution* sol) {
  const int nf = static_cast<int>(o.free_params.size());
  const Eigen::MatrixXd H =
      c.data_information + (prior.enabled ? prior.information : Eigen::MatrixXd::Zero(nf, nf));
  sol->variance_factor = VarianceFactor(c.chi2, c.inliers, nf);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(H);
  sol->covariance =
      lu.isInvertible()
          ? Eigen::MatrixXd(lu.inverse() * std::max(1.0, sol->variance_factor))
          : Eigen::MatrixXd::Constant(nf, nf, std::numeric_limits<double>::infinity());
  Eigen::FullPivLU<Eigen::MatrixXd> lud(c.data_information);
  const Eigen::MatrixXd Cd =
      lud.isInvertible() ? Eigen::MatrixXd(lud.inverse()) : Eigen::MatrixXd();
  sol->observability.clear();
  for (int i = 0; i < nf; ++i) {
    CoordinateSupport r;
    r.name = o.free_params[i];
    r.posterior_sigma = std::sqrt(std::max(0.0, sol->covariance(i, i)));
    r.prior_sigma = prior.enabled ? 1 / std::sqrt(prior.information(i, i))
                                  : std::numeric_limits<double>::infinity();
    r.data_sigma = Cd.size()
                       ? std::sqrt(std::max(0.0, Cd(i, i)) * std::max(1.0, sol->variance_factor))
                       : std::numeric_limits<double>::infinity();
    sol->sigma[r.name] = r.posterior_sigma;
    sol->observability.push_back(r);
  }
  // Weakest direction of the data in units of the prior sigmas (or of the posterior sigmas
  // without a prior): the smallest eigenvalue of D H_data D.
  Eigen::VectorXd d(nf);
  for (int i = 0; i < nf; ++i)
    d(i) =
        prior.enabled ? sol->observability[i].prior_sigma : sol->observability[i].posterior_sigma;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es =
      ScaledInformationEigen(c.data_information, d);
  if (es.info() == Eigen::Success && nf > 0) {
    const Eigen::VectorXd v = es.eigenvectors().col(0);
    std::vector<std::pair<double, int>> comp;
    comp.reserve(nf);
    for (int i = 0; i < nf; ++i) comp.emplace_back(-std::abs(v(i)), i);
    std::sort(comp.begin(), comp.end());
    std::ostringstream w;
    w << o.free_params[comp[0].second];
    if (nf > 1 && -comp[1].first > kMinNamedComponent)
      w << " against " << o.free_params[comp[1].second];
    const double ev = es.eigenvalues()(0);
    w << ": data-only 1-sigma along it " << std::setprecision(3)
      << (ev > 0 ? 1 / std::sqrt(ev) : std::numeric_limits<double>::infinity())
      << (prior.enabled ? " prior sigmas" : " posterior sigmas");
    sol->weakest_direction = w.str();
  }
}

// The systematic floor, per keypoint as px RMS whitened like the residual (whose noise is both
// keypoints'), from the option and from what the residuals' smooth structure beyond the model shows
// (the larger): a rendered image leaves ~0, a real rectified image its residual warp.
double SystematicFloorWhitened(const std::vector<StereoMatch>& m, const CoreResult& c,
                               const StereoRig& initial, const EpipolarSolveOptions& o,
                               EpipolarSolution* sol) {
  const Eigen::Index n = c.data_residuals.size();
  Eigen::VectorXd x(n), y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Vector3d v = Eigen::Vector3d::UnitZ();
    LeftRay(initial.left, m[c.inlier_matches[static_cast<size_t>(i)]].ql, &v);
    x(i) = v.x() / v.z();
    y(i) = v.y() / v.z();
  }
  const double sigma = o.pixel_sigma * std::sqrt(2.0);
  const double structured = StructuredResidualRms(PolynomialField(x, y, kSystematicFieldDegree),
                                                  c.data_jacobian, c.data_residuals);
  sol->structured_residual_px = structured * sigma;
  const double floor = std::max(o.systematic_px / o.pixel_sigma, structured);
  sol->systematic_floor_px = floor * sigma;
  return floor;
}

// The splits of the inlier matches whose estimates must agree: frames (the first and second half
// in time) and image halves (left / right, top / bottom of the left image).
std::vector<DataSplit> MatchSplits(const std::vector<StereoMatch>& m, const CoreResult& c) {
  std::vector<double> epoch, u, v;
  for (int i : c.inlier_matches) {
    epoch.push_back(m[i].epoch);
    u.push_back(m[i].ql.x());
    v.push_back(m[i].ql.y());
  }
  return {SplitAtMedian("first / second (in time)", epoch), SplitAtMedian("left / right image", u),
          SplitAtMedian("top / bottom image", v)};
}

// Systematic sigma, split consistency and the hold decision of every free coordinate.
void HoldSupport(const std::vector<StereoMatch>& m, const CoreResult& c, const StereoRig& initial,
                 const Prior& prior, const EpipolarSolveOptions& o, EpipolarSolution* sol) {
  const int nf = static_cast<int>(o.free_params.size());
  if (c.data_residuals.size() <= nf) return;
  const Eigen::MatrixXd P = prior.enabled ? prior.information : Eigen::MatrixXd::Zero(nf, nf);
  const std::vector<int> free_idx = FreeIndices(o.free_params);
  Eigen::VectorXd offset(nf);
  for (int i = 0; i < nf; ++i) offset(i) = c.x[free_idx[i]] - prior.mean[free_idx[i]];
  const double floor = SystematicFloorWhitened(m, c, initial, o, sol);
  const double rows = static_cast<double>(c.data_residuals.size());
  const Eigen::LDLT<Eigen::MatrixXd> total(c.data_information + P);
  const Eigen::MatrixXd G = Eigen::MatrixXd::Identity(nf, nf);
  for (int i = 0; i < nf; ++i) {
    CoordinateSupport& r = sol->observability[i];
    if (prior.enabled)
      r.systematic_sigma = SystematicSigma(total, c.data_information, G.col(i), r.prior_sigma,
                                           floor * std::sqrt(rows));
  }
  TestSplits(c.data_jacobian, c.data_residuals, P, P * offset, MatchSplits(m, c), G,
             sol->variance_factor, o.systematic_px / o.pixel_sigma, &sol->observability);
  for (CoordinateSupport& r : sol->observability) {
    r.held_reason = prior.enabled ? HoldReason(r) : "";
    r.held_by_prior = !r.held_reason.empty();
  }
}

// The held parameters' consider covariance (epipolar_consider.h) added to the posterior; not
// scaled by the variance factor (it is the held values' uncertainty, not the data's noise).
void AddConsider(const std::vector<StereoMatch>& m, const CoreResult& c, const StereoRig& initial,
                 const Prior& prior, const EpipolarSolveOptions& o, EpipolarSolution* sol) {
  const std::vector<int> free_idx = FreeIndices(o.free_params);
  const int nf = static_cast<int>(free_idx.size());
  const Eigen::MatrixXd G = HeldSensitivity(
      m, c.inlier_matches, initial, c.x, free_idx, o.held.names, o.pixel_sigma * std::sqrt(2.0),
      prior.enabled ? prior.information : Eigen::MatrixXd::Zero(nf, nf));
  sol->consider_covariance = G * o.held.covariance * G.transpose();
  sol->covariance += sol->consider_covariance;
  for (int i = 0; i < nf; ++i) {
    sol->sigma[o.free_params[i]] = std::sqrt(std::max(0.0, sol->covariance(i, i)));
    sol->observability[i].consider_sigma = std::sqrt(std::max(0.0, sol->consider_covariance(i, i)));
  }
}

// The held uncertainty with the coordinates `names` added at their prior sigmas (those that are
// RigState parameters: a held focal ratio has no consider term).
HeldUncertainty WithHeld(const HeldUncertainty& h, const std::vector<std::string>& names,
                         const EpipolarSolveOptions& o) {
  HeldUncertainty out = h;
  for (const std::string& n : names) {
    if (n == "right.focal_ratio") continue;
    const Eigen::Index k = static_cast<Eigen::Index>(out.names.size());
    out.names.push_back(n);
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(k + 1, k + 1);
    if (k > 0) c.topLeftCorner(k, k) = out.covariance;
    c(k, k) = std::pow(o.prior_sigma.at(n), 2);
    out.covariance = c;
  }
  return out;
}

// Hold what the data do not decide (HoldReason) at the prior mean and solve the rest again from
// the first solve's state, as SRE does. The held coordinates keep their prior sigma, and their
// uncertainty enters the free ones' through the consider covariance; observability stays the
// first solve's (what the data said about every coordinate).
void HoldAndResolve(const std::vector<StereoMatch>& m, const StereoRig& initial,
                    const EpipolarSolveOptions& o, int num_threads, EpipolarSolution* sol) {
  std::vector<std::string> held, free;
  for (const CoordinateSupport& r : sol->observability)
    (r.held_by_prior ? held : free).push_back(r.name);
  if (held.empty()) return;
  State x0 = sol->x;
  for (const std::string& n : held) {
    const int k = FreeIndices({n}).front();
    x0[k] = o.prior_mean[k];
  }
  const std::vector<CoordinateSupport> first = sol->observability;
  const std::vector<std::string> all_free = sol->free_params;
  const double floor_px = sol->systematic_floor_px, structured_px = sol->structured_residual_px;
  if (free.empty()) {
    sol->x = x0;
    for (const CoordinateSupport& r : first) sol->sigma[r.name] = r.prior_sigma;
  } else {
    EpipolarSolveOptions ho = o;
    ho.free_params = free;
    ho.held = WithHeld(o.held, held, o);
    const Prior prior = DiagonalPrior(ho);
    std::vector<int> all(m.size());
    std::iota(all.begin(), all.end(), 0);
    const CoreResult c = SolveCore(m, all, initial, x0, prior, ho, num_threads);
    EpipolarSolution out;
    out.x = c.x;
    out.used = c.used;
    out.inliers = c.inliers;
    out.median_abs_before_px = sol->median_abs_before_px;
    out.median_abs_after_px = c.median_after;
    out.rms_after_px = c.rms_after;
    out.iterations = sol->iterations + c.iterations;
    out.termination = c.termination;
    out.free_params = free;
    Report(c, prior, ho, &out);
    if (!ho.held.empty()) AddConsider(m, c, initial, prior, ho, &out);
    out.weakest_direction = sol->weakest_direction;
    *sol = out;
  }
  // Covariance over every coordinate that was free: the held ones uncorrelated at their prior.
  const Eigen::Index n = static_cast<Eigen::Index>(all_free.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto fi = std::find(free.begin(), free.end(), all_free[i]);
      const auto fj = std::find(free.begin(), free.end(), all_free[j]);
      if (fi != free.end() && fj != free.end())
        C(i, j) = sol->covariance(fi - free.begin(), fj - free.begin());
      else if (i == j)
        C(i, j) = std::pow(first[i].prior_sigma, 2);
    }
  for (const CoordinateSupport& r : first)
    if (r.held_by_prior) sol->sigma[r.name] = r.prior_sigma;
  sol->covariance = C;
  sol->free_params = all_free;
  sol->observability = first;
  sol->systematic_floor_px = floor_px;
  sol->structured_residual_px = structured_px;
}

// Each estimated coordinate's systematic share (uncertainty.h WithSystematic) added to the
// reported covariance and sigma.
void AddSystematicShare(EpipolarSolution* sol) {
  for (size_t i = 0; i < sol->observability.size(); ++i) {
    const CoordinateSupport& c = sol->observability[i];
    if (c.held_by_prior || !std::isfinite(c.systematic_sigma)) continue;
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    sol->covariance(k, k) += c.systematic_sigma * c.systematic_sigma;
    sol->sigma[c.name] = std::sqrt(std::max(0.0, sol->covariance(k, k)));
  }
}

}  // namespace

EpipolarSolution SolveEpipolar(const std::vector<StereoMatch>& matches, const StereoRig& initial,
                               const EpipolarSolveOptions& o, int num_threads) {
  const Stopwatch watch;
  std::vector<int> all(matches.size());
  for (size_t i = 0; i < matches.size(); ++i) all[i] = static_cast<int>(i);
  const Prior prior = DiagonalPrior(o);
  const CoreResult c =
      SolveCore(matches, all, initial, EpipolarStateFromRig(initial), prior, o, num_threads);
  EpipolarSolution sol;
  sol.x = c.x;
  sol.free_params = o.free_params;
  sol.used = c.used;
  sol.inliers = c.inliers;
  sol.median_abs_before_px = c.median_before;
  sol.median_abs_after_px = c.median_after;
  sol.rms_after_px = c.rms_after;
  sol.iterations = c.iterations;
  sol.termination = c.termination;
  Report(c, prior, o, &sol);
  HoldSupport(matches, c, initial, prior, o, &sol);
  if (!o.held.empty()) AddConsider(matches, c, initial, prior, o, &sol);
  if (o.hold) HoldAndResolve(matches, initial, o, num_threads, &sol);
  AddSystematicShare(&sol);
  sol.seconds = watch.Seconds();
  return sol;
}

EpipolarSolution SolveEpipolarIncremental(const std::vector<StereoMatch>& matches,
                                          const StereoRig& initial, const EpipolarSolveOptions& o,
                                          const std::function<void(const EpipolarEpoch&)>& on_epoch,
                                          int num_threads) {
  const Stopwatch watch;
  std::map<int, std::vector<int>> by_epoch;
  for (size_t i = 0; i < matches.size(); ++i)
    by_epoch[matches[i].epoch].push_back(static_cast<int>(i));
  const std::vector<int> free_idx = FreeIndices(o.free_params);
  const int nf = static_cast<int>(free_idx.size());
  // Random-walk step per epoch (the process noise Q) on the free coordinates.
  Eigen::VectorXd q(nf);
  for (int i = 0; i < nf; ++i) {
    const int k = free_idx[i];
    q(i) = k <= kEpiYaw ? o.rotation_walk_deg / kRadToDeg
                        : (k == kEpiFocalRatio ? o.focal_ratio_walk : o.principal_point_walk_px);
  }
  Prior state = DiagonalPrior(o);
  state.enabled = true;
  state.mean = EpipolarStateFromRig(initial);
  if (!o.prior_enabled) state.information = Eigen::MatrixXd::Identity(nf, nf) * kNoPriorInformation;
  Eigen::MatrixXd P = state.information.inverse();
  EpipolarSolution sol;
  sol.free_params = o.free_params;
  CoreResult last;
  for (const auto& [epoch, idx] : by_epoch) {
    P += Eigen::MatrixXd(q.array().square().matrix().asDiagonal());  // predict
    state.information = P.inverse();
    if (static_cast<int>(idx.size()) < kMinEpipolarMatches) continue;  // the prediction stands
    EpipolarSolveOptions oe = o;
    last = SolveCore(matches, idx, initial, state.mean, state, oe, num_threads);
    Eigen::MatrixXd H = last.data_information + state.information;
    P = H.inverse();
    state.mean = last.x;
    EpipolarEpoch e;
    e.epoch = epoch;
    e.matches = last.used;
    e.x = last.x;
    for (int i = 0; i < nf; ++i) e.sigma[o.free_params[i]] = std::sqrt(std::max(0.0, P(i, i)));
    on_epoch(e);
    sol.used += last.used;
    sol.inliers += last.inliers;
    sol.iterations += last.iterations;
  }
  if (sol.used == 0)
    throw RuntimeFailure("epipolar: no epoch had >= " + std::to_string(kMinEpipolarMatches) +
                         " stereo matches to update the filter");
  sol.x = state.mean;
  sol.termination = last.termination;
  sol.median_abs_after_px = last.median_after;
  sol.rms_after_px = last.rms_after;
  sol.covariance = P;
  for (int i = 0; i < nf; ++i) {
    CoordinateSupport r;
    r.name = o.free_params[i];
    r.posterior_sigma = std::sqrt(std::max(0.0, P(i, i)));
    r.prior_sigma =
        o.prior_enabled ? o.prior_sigma.at(r.name) : std::numeric_limits<double>::infinity();
    r.data_sigma = std::numeric_limits<double>::quiet_NaN();  // not separated in the filter
    sol.sigma[r.name] = r.posterior_sigma;
    sol.observability.push_back(r);
  }
  sol.seconds = watch.Seconds();
  return sol;
}

}  // namespace stereocal::selfcal
