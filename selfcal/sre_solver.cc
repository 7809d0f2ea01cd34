#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // see sre_cost.cc
#include "selfcal/sre_solver.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "core/timer.h"
#include "selfcal/sre_cost.h"
#include "selfcal/sre_internal.h"

namespace stereocal::selfcal {

using namespace sre_internal;  // the solve's building blocks

const char* ConstellationName(Constellation c) {
  return c == Constellation::kSre1 ? "sre1" : "sre2";
}

const OptionNames<NavPriorForm>& NavPriorNames() {
  static const OptionNames<NavPriorForm> names = {{"gauss-markov", NavPriorForm::kGaussMarkov},
                                                  {"white", NavPriorForm::kWhite}};
  return names;
}

void SreSolveOptions::Check() const {
  if (!(pixel_sigma > 0)) throw InputError("selfcal: pixel sigma must be positive");
  if (!(motion_sigma >= 0)) throw InputError("selfcal: motion sigma must be >= 0");
  if (!(min_range > 0 && max_range > min_range)) throw InputError("selfcal: bad range gates");
  if (stages.outer_iterations < 1 || max_iterations < 1)
    throw InputError("selfcal: iterations must be >= 1");
  if (free_params.empty()) throw InputError("selfcal: no free parameter");
  for (int i = 0; i < 6; ++i)
    if (!(nav_error.Sigma(i) > 0 && nav_error.Tau(i) > 0))
      throw InputError("selfcal: navigation error sigmas and correlation times must be positive");
  if (!(systematic_px >= 0 && std::isfinite(systematic_px)))
    throw InputError("--systematic-px: must be a finite number >= 0");
  if (!(initial_epipolar_gate_px > 0 && temporal_epipolar_gate_px > 0))
    throw InputError("selfcal: epipolar gates must be positive");
  if (!(depth_split_m >= 0 && std::isfinite(depth_split_m)))
    throw InputError("--depth-split-m: must be a finite number >= 0 (0: the median depth)");
}

namespace {

// StateSane: a solve that moves a focal length by more than this fraction, a principal point by
// more than this fraction of the image, or the relative rotation by more than this many radians
// (28 deg) has left any plausible drift of a stereo rig: it diverged.
constexpr double kSaneFocalChange = 0.2;
constexpr double kSanePrincipalPointShift = 0.25;
constexpr double kSaneRotationRad = 0.5;
// Observability report: the weakest directions and, in each, the largest components (those below
// kMinComponent of the unit eigenvector are too small to name).
constexpr int kNumWeakDirections = 4;
constexpr int kMaxComponents = 4;
constexpr double kMinComponent = 0.3;
// The epipolar distances' reported high quantile (SreSolution::epipolar_stereo_px[1]).
constexpr double kEpipolarHighQuantile = 0.99;
// LM stopping rules besides the relative cost decrease (SolveOnce's function_tolerance).
constexpr double kParameterTolerance = 1e-8;
constexpr double kGradientTolerance = 1e-12;

bool StateSane(const RigState& s, const RigState& init) {
  for (int k = 0; k < kNumBlocks; ++k)
    for (int i = 0; i < s.BlockSize(k); ++i)
      if (!std::isfinite(s.BlockData(k)[i])) return false;
  for (int c = 0; c < 2; ++c) {
    const std::vector<double>& a = c == 0 ? s.left : s.right;
    const std::vector<double>& b = c == 0 ? init.left : init.right;
    if (std::abs(a[0] / b[0] - 1) > kSaneFocalChange ||
        std::abs(a[1] / b[1] - 1) > kSaneFocalChange)
      return false;
    if (std::abs(a[2] - b[2]) > kSanePrincipalPointShift * s.width ||
        std::abs(a[3] - b[3]) > kSanePrincipalPointShift * s.height)
      return false;
  }
  const double t2 = s.baseline_dir[0] * s.baseline_dir[0] + s.baseline_dir[1] * s.baseline_dir[1];
  if (t2 >= s.baseline_length * s.baseline_length) return false;
  for (double a : s.rotation)
    if (std::abs(a) > kSaneRotationRad) return false;  // not a stereo rig any more
  return true;
}

// Observability: eigen-analysis of the data-only whitened information matrix J^T J in units of
// the prior sigmas.
// Navigation corrections are nuisance parameters: their (data + prior) information is
// marginalised out by a Schur complement, so the report is about the rig alone.
std::vector<WeakDirection> Observability(const SolveInformation& info, const FreeLayout& layout,
                                         const RigState& s, const SreSolveOptions& o) {
  std::vector<WeakDirection> out;
  if (info.data.rows() == 0) return out;
  // The navigation priors touch only the corrections: the rig block stays data-only, and the
  // corrections' block gets their prior information for the Schur complement.
  const int n = info.num_rig;
  const Eigen::MatrixXd H = MarginalInformation(info.data + info.nav_prior, n);
  Eigen::VectorXd scale(n);
  for (int i = 0; i < n; ++i) {
    auto it = o.prior.sigma.find(layout.names[i]);
    scale[i] = it != o.prior.sigma.end() ? it->second : DefaultDriftSigma(layout.names[i], s);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es = ScaledInformationEigen(H, scale);
  for (int k = 0; k < std::min(n, kNumWeakDirections); ++k) {
    WeakDirection w;
    const double ev = std::max(es.eigenvalues()[k], 1e-30);
    w.data_sigma_in_prior_sigmas = 1.0 / std::sqrt(ev);
    Eigen::VectorXd v = es.eigenvectors().col(k);
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int a, int c) { return std::abs(v[a]) > std::abs(v[c]); });
    if (v[order[0]] < 0) v = -v;
    std::ostringstream words;
    std::vector<std::string> with, against;
    for (int i = 0; i < n; ++i) {
      const int j = order[i];
      if (i >= kMaxComponents || (i > 0 && std::abs(v[j]) < kMinComponent)) break;
      w.components.push_back({layout.names[j], v[j]});
      (v[j] > 0 ? with : against).push_back(DisplayName(layout.names[j]));
    }
    for (size_t i = 0; i < with.size(); ++i) words << (i ? " with " : "") << with[i];
    for (size_t i = 0; i < against.size(); ++i) words << (i ? " and " : " against ") << against[i];
    if (with.size() + against.size() == 1) words << " alone";
    w.words = words.str();
    out.push_back(w);
  }
  return out;
}

// LM settings of SRE's solves: every solve but the last only sets the weights and the outlier
// gate of the next one (`function_tolerance`), the last one `last_function_tolerance`.
StageSettings SreStageSettings(const SreSolveOptions& o, double function_tolerance,
                               double last_function_tolerance, int num_threads) {
  StageSettings st;
  st.max_iterations = o.max_iterations;
  st.num_threads = num_threads;
  st.function_tolerance = function_tolerance;
  st.last_function_tolerance = last_function_tolerance;
  st.parameter_tolerance = kParameterTolerance;
  st.gradient_tolerance = kGradientTolerance;
  st.verbose = o.verbose;
  return st;
}

// The weighted problem of one solve (weights fixed within it) at *s, *corr.
StageProblem BuildStage(const SreData& data, RigState* s, Corrections* corr, const Selection& sel,
                        const FreeLayout& layout, const SreSolveOptions& o, Built* built) {
  *built = Build(data, s, corr, sel, layout, o);
  // Rig blocks are dense (every residual), the nav corrections sparse: sparse Cholesky.
  return {built->problem.get(), built->nav_blocks.empty() ? LinearSolver::kDenseNormalCholesky
                                                          : LinearSolver::kSparseNormalCholesky};
}

// RMS of the estimated navigation corrections (epochs that have one).
void NavCorrectionRms(const Corrections& corr, SreSolution* sol) {
  double sp = 0, sa = 0;
  int ne = 0;
  for (const auto& c : corr) {
    if (c == std::array<double, 6>{0, 0, 0, 0, 0, 0}) continue;
    sa += c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    sp += c[3] * c[3] + c[4] * c[4] + c[5] * c[5];
    ++ne;
  }
  if (ne > 0) {
    sol->nav_position_correction_rms = std::sqrt(sp / (3 * ne));
    sol->nav_attitude_correction_rms_deg = std::sqrt(sa / (3 * ne)) * kRadToDeg;
  }
}

// Median and kEpipolarHighQuantile of the used triplets' epipolar distances at the solution.
void EpipolarQuantiles(const SreData& data, const Selection& after, const Corrections& corr,
                       SreSolution* sol) {
  std::vector<double> ab, cb;
  for (const Weighted& w : after.sre) {
    const Triplet& t = data.triplets[w.index];
    double a, c;
    if (TripletEpipolarPx(sol->state, t.obs, corr[t.obs[1].epoch].data(),
                          corr[t.obs[2].epoch].data(), &a, &c)) {
      ab.push_back(a);
      cb.push_back(c);
    }
  }
  auto quantiles = [](std::vector<double> v, double* out) {
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    out[0] = v[v.size() / 2];
    out[1] = v[std::min(v.size() - 1, static_cast<size_t>(kEpipolarHighQuantile * v.size()))];
  };
  quantiles(std::move(ab), sol->epipolar_stereo_px);
  quantiles(std::move(cb), sol->epipolar_temporal_px);
}

// Used and inlier counts per constellation and of the coplanarity residuals.
void InlierCounts(const SreData& data, const Selection& after, const SreSolveOptions& o,
                  SreSolution* sol) {
  for (int c = 0; c < kNumConstellations; ++c) {
    sol->used[c] = after.used[c];
    sol->inliers[c] = 0;
  }
  for (const Weighted& w : after.sre)
    if (std::abs(w.raw / w.sigma) < o.stages.inlier_threshold)
      ++sol->inliers[static_cast<int>(data.triplets[w.index].constellation)];
  sol->coplanarity_used = static_cast<int>(after.cop.size());
  sol->coplanarity_inliers = 0;
  for (const Weighted& w : after.cop)
    if (std::abs(w.raw / w.sigma) < o.stages.inlier_threshold) ++sol->coplanarity_inliers;
}

// A posteriori variance factor over the inliers (robust fits: outliers would inflate it).
double InlierVarianceFactor(const Selection& after, const SreSolveOptions& o, int num_free) {
  double chi2 = 0;
  int m = 0;
  for (const auto* v : {&after.sre, &after.cop})
    for (const Weighted& w : *v) {
      const double wh = w.raw / w.sigma;
      if (std::abs(wh) < o.stages.inlier_threshold) {
        chi2 += wh * wh;
        ++m;
      }
    }
  return VarianceFactor(chi2, m, num_free);
}

// ceres::Covariance of the free rig parameters, scaled by max(1, variance factor), and their
// sigmas; left empty when Ceres cannot compute it.
void Covariance(const Built& b, const FreeLayout& layout, const SreSolveOptions& o, int num_threads,
                SreSolution* sol) {
  if (!o.compute_covariance || b.free_blocks.empty()) return;
  const int n = static_cast<int>(layout.names.size());
  ceres::Covariance::Options co;
  co.algorithm_type = b.nav_blocks.empty() ? ceres::DENSE_SVD : ceres::SPARSE_QR;
  co.num_threads = num_threads;
  if (b.nav_blocks.empty()) co.null_space_rank = -1;
  ceres::Covariance cov(co);
  std::vector<const double*> blocks(b.free_blocks.begin(), b.free_blocks.end());
  if (!cov.Compute(blocks, b.problem.get())) return;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(n, n);
  if (!cov.GetCovarianceMatrixInTangentSpace(blocks, C.data())) return;
  sol->covariance = C * std::max(1.0, sol->variance_factor);
  for (int i = 0; i < n; ++i)
    sol->sigma[layout.names[i]] = std::sqrt(std::max(0.0, sol->covariance(i, i)));
}

// Statistics, covariance and observability at the solution (weights of the final state); the
// last two only when `uncertainty` (the re-solve with held coordinates reports the first solve's).
void Finish(const SreData& data, const Selection& sel_before, const FreeLayout& layout,
            const SreSolveOptions& o, Corrections corr, bool uncertainty, int num_threads,
            SreSolution* sol) {
  const Selection after = Select(data, sol->state, corr, o);
  sol->nav_corrections = corr;
  NavCorrectionRms(corr, sol);
  sol->sre_before = Stats(sel_before.sre);
  sol->coplanarity_before = Stats(sel_before.cop);
  sol->sre_after = Stats(after.sre);
  sol->coplanarity_after = Stats(after.cop);
  EpipolarQuantiles(data, after, corr, sol);
  InlierCounts(data, after, o, sol);
  sol->free_params = layout.names;
  sol->variance_factor = InlierVarianceFactor(after, o, static_cast<int>(layout.names.size()));
  if (!uncertainty) return;

  Stopwatch watch;
  RigState s = sol->state;
  Built b = Build(data, &s, &corr, after, layout, o);
  if (EvaluateInformation(*b.problem, b, layout, num_threads, &sol->information))
    sol->weakest = Observability(sol->information, layout, s, o);
  const double observability_seconds = watch.Lap();
  Covariance(b, layout, o, num_threads, sol);
  if (o.verbose)
    std::cerr << "selfcal: observability " << observability_seconds << " s, covariance "
              << watch.Seconds() << " s\n";
}

}  // namespace

// Prior sigma of a parameter (its individual sigma) or of a focal coordinate.
double sre_internal::PriorSigmaOf(const SreSolveOptions& o, const std::string& name) {
  for (int h = 0; h < kNumFocalCoords; ++h)
    if (name == kFocalCoordNames[h]) return o.prior.focal.sigma[h];
  auto it = o.prior.sigma.find(name);
  return it != o.prior.sigma.end() ? it->second : 0.0;
}

// Gradient of a coordinate with respect to the free parameters (covariance order) and the
// direction that changes it alone by one unit.
void sre_internal::CoordinateVectors(const SreSolution& sol, const std::string& name,
                                     Eigen::VectorXd* grad, Eigen::VectorXd* dir) {
  const int n = static_cast<int>(sol.free_params.size());
  *grad = Eigen::VectorXd::Zero(n);
  *dir = Eigen::VectorXd::Zero(n);
  auto index = [&](const std::string& p) {
    return static_cast<int>(std::find(sol.free_params.begin(), sol.free_params.end(), p) -
                            sol.free_params.begin());
  };
  for (int h = 0; h < kNumFocalCoords; ++h) {
    if (name != kFocalCoordNames[h]) continue;
    const Eigen::Vector4d g = FocalCoordGradient(sol.state, h),
                          d = FocalCoordDirection(sol.state, h);
    const char* focal[4] = {"left.fx", "left.fy", "right.fx", "right.fy"};
    for (int i = 0; i < 4; ++i) {
      (*grad)[index(focal[i])] = g[i];
      (*dir)[index(focal[i])] = d[i];
    }
    return;
  }
  (*grad)[index(name)] = (*dir)[index(name)] = 1;
}

namespace {

// CoordinateSupport of every free parameter (the focal lengths as focal coordinates when the
// focal prior is structured) from the posterior covariance.
std::vector<CoordinateSupport> Support(const SreSolution& sol, const SreSolveOptions& o) {
  std::vector<CoordinateSupport> out;
  if (sol.covariance.rows() != static_cast<int>(sol.free_params.size())) return out;
  std::vector<std::string> names;
  const bool structured = FocalStructured(o);
  for (const std::string& p : sol.free_params)
    if (!structured || (p != "left.fx" && p != "left.fy" && p != "right.fx" && p != "right.fy"))
      names.push_back(p);
  if (structured)
    for (int h = 0; h < kNumFocalCoords; ++h) names.push_back(kFocalCoordNames[h]);
  // Systematic error: a keypoint error e (px RMS) on every residual, in the pattern that moves a
  // coordinate most, moves the data's answer by e / pixel_sigma * sqrt(rows) * |J u|, with
  // u = H'^-1 g the coordinate's influence vector on the whole problem (rig and corrections) and
  // H' the information without the coordinate's own prior (Cauchy-Schwarz; Sherman-Morrison
  // from H^-1 g). Unlike noise it does not average out over observations.
  const SolveInformation& im = sol.information;
  const int n = static_cast<int>(sol.free_params.size());
  const bool systematic = o.systematic_px > 0 && im.num_rig == n && im.data.rows() >= n;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
  if (systematic) {
    ldlt.compute(im.data + im.nav_prior + im.rig_prior);
  }
  // The option's floor only: the coplanarity residuals' structure (structured_coplanarity) is
  // reported but not used here, as it measured 0.1-0.3 residual sigmas on exact synthetic
  // data, unexplained (docs/selfcal.md "The measured systematic floor").
  const double per_unit =
      systematic ? o.systematic_px / o.pixel_sigma * std::sqrt(static_cast<double>(im.data_rows))
                 : 0.0;
  for (const std::string& name : names) {
    CoordinateSupport c;
    c.name = name;
    c.prior_sigma = PriorSigmaOf(o, name);
    Eigen::VectorXd g, d;
    CoordinateVectors(sol, name, &g, &d);
    if (systematic && c.prior_sigma > 0)
      c.systematic_sigma = SystematicSigma(ldlt, im.data, g, c.prior_sigma, per_unit);
    c.posterior_sigma = std::sqrt(std::max(0.0, g.dot(sol.covariance * g)));
    c.data_sigma = DataSigmaFromPosterior(c.posterior_sigma, c.prior_sigma);
    c.held_reason = HoldReason(c);
    c.held_by_prior = !c.held_reason.empty();
    out.push_back(c);
  }
  return out;
}

// The reported covariance `C` (free_params order) with each estimated coordinate's systematic
// share added along its direction (uncertainty.h WithSystematic), and the sigmas from it.
void AddSystematicShare(const SreSolution& ref, Eigen::MatrixXd C, SreSolution* out) {
  for (const CoordinateSupport& c : ref.support) {
    if (c.held_by_prior || !std::isfinite(c.systematic_sigma)) continue;
    Eigen::VectorXd g, d;
    CoordinateVectors(ref, c.name, &g, &d);
    C += c.systematic_sigma * c.systematic_sigma * d * d.transpose();
  }
  out->covariance = C;
  out->sigma.clear();
  for (int i = 0; i < C.rows(); ++i)
    out->sigma[ref.free_params[i]] = std::sqrt(std::max(0.0, C(i, i)));
}

}  // namespace

// Held focal coordinates start at the prior too (the others keep their solved values).
void sre_internal::MoveHeldFocalToPrior(const SreSolveOptions& before, const SreSolveOptions& held,
                                        RigState* start) {
  Eigen::Vector4d to_prior = Eigen::Vector4d::Zero();
  const Eigen::Vector4d coords = FocalCoords(*start, before.prior.mean);
  for (int h = 0; h < kNumFocalCoords; ++h)
    if (held.prior.focal.held[h] && !before.prior.focal.held[h]) to_prior[h] = -coords[h];
  if (to_prior.isZero()) return;
  const Eigen::Vector4d dlog = FocalCoordMatrix().inverse() * to_prior;
  for (int i = 0; i < 2; ++i) {
    start->left[i] *= std::exp(dlog[i]);
    start->right[i] *= std::exp(dlog[2 + i]);
  }
}

SreSolution SolveSre(const SreData& data, const RigState& init, const SreSolveOptions& o,
                     int num_threads) {
  o.Check();
  SreSolution sol = SolveSreUnheld(data, init, o, num_threads);
  if (!o.prior.enabled) return sol;
  sol.support = Support(sol, o);
  if (o.depth_split && FocalStructured(o)) {
    sol.depth_split = FocalDepthSplits(data, sol, o, num_threads, &sol.support);
    for (const CoordinateSplit& c : sol.depth_split)
      if (o.verbose) std::cerr << "selfcal: depth split: " << c.note << "\n";
  }
  if (!o.hold_unsupported) return sol;
  // Hold what the data cannot support at the prior and solve again from this solution.
  SreSolveOptions held = o;
  RigState start = sol.state;
  std::vector<std::string> names;
  for (const CoordinateSupport& c : sol.support) {
    if (!c.held_by_prior) continue;
    names.push_back(c.name);
    bool focal = false;
    for (int h = 0; h < kNumFocalCoords; ++h)
      if (c.name == kFocalCoordNames[h]) focal = held.prior.focal.held[h] = true;
    if (focal) continue;
    held.free_params.erase(std::find(held.free_params.begin(), held.free_params.end(), c.name));
    const ParamRef p = *FindParam(start.lens, c.name);
    SetParam(&start, p, GetParam(o.prior.mean, p));
  }
  if (names.empty()) {
    AddSystematicShare(sol, sol.covariance, &sol);
    return sol;
  }
  if (o.verbose) {
    std::cerr << "selfcal: held by the prior:";
    for (const std::string& n : names) std::cerr << " " << n;
    std::cerr << "\n";
  }
  if (held.free_params.empty()) held.free_params = {names.front()};  // nothing left: report only
  // Its covariance and observability would be thrown away (the reported ones are the unheld
  // solve's, below): not computed (about 1 s of 147 pairs' 10 s solve).
  MoveHeldFocalToPrior(o, held, &start);
  // From the first solve's navigation corrections as well: started from zero corrections with
  // the solved rig, the re-solve began far from both and LM ended in a worse minimum although
  // the held coordinates had hardly moved (docs/selfcal.md, "The held re-solve starts where the
  // first solve ended").
  SreSolution out = SolveSreUnheld(data, start, held, num_threads, false, &sol.nav_corrections);
  // Reported uncertainty: the unheld posterior, with each held coordinate's variance raised to
  // its prior's (it sits at the prior mean, as uncertain as the prior says).
  Eigen::MatrixXd C = sol.covariance;
  for (const CoordinateSupport& c : sol.support) {
    if (!c.held_by_prior) continue;
    Eigen::VectorXd g, d;
    CoordinateVectors(sol, c.name, &g, &d);
    const double extra = c.prior_sigma * c.prior_sigma - c.posterior_sigma * c.posterior_sigma;
    if (extra > 0) C += extra * d * d.transpose();
  }
  out.free_params = sol.free_params;
  AddSystematicShare(sol, C, &out);
  out.support = sol.support;
  out.depth_split = sol.depth_split;
  out.weakest = sol.weakest;
  out.information = std::move(sol.information);
  // "Before" is at the initial calibration, where the first solve started.
  out.sre_before = sol.sre_before;
  out.coplanarity_before = sol.coplanarity_before;
  out.iterations += sol.iterations;
  out.seconds += sol.seconds;
  return out;
}

SreSolution sre_internal::SolveSreUnheld(const SreData& data, const RigState& init,
                                         const SreSolveOptions& o, int num_threads,
                                         bool uncertainty, const Corrections* start_corrections) {
  const Stopwatch watch;
  const FreeLayout layout = Layout(init, o.free_params);
  SreSolution sol;
  sol.state = init;
  Corrections corr = start_corrections != nullptr
                         ? *start_corrections
                         : Corrections(NumEpochs(data), std::array<double, 6>{0, 0, 0, 0, 0, 0});
  const Selection first = Select(data, init, corr, o, FirstSolveGates(o));
  CheckCounts(first, data);
  Selection sel = first;
  // One stage's problem and the state and corrections it solves for, made anew for each stage
  // and gone once accepted: with the navigation corrections the problem is large, and two of
  // them need not be alive at once.
  struct Stage {
    Stage(const RigState& s0, const Corrections& c0) : s(s0), c(c0) {}
    Built built;
    RigState s;
    Corrections c;
  };
  std::optional<Stage> stage;
  // Speed (the Jacobian evaluation is ~0.35 s on s1-apriltags, 2 cores): with a relative cost
  // tolerance of 1e-7 LM crawled many iterations after the first few while the rig hardly moved
  // (docs/selfcal.md "Speed"): 1e-4 for the solves that only set the next one's weights, 1e-5
  // for the last.
  const StageSettings settings = SreStageSettings(o, 1e-4, 1e-5, num_threads);
  auto build = [&](int outer) {
    // Refreshed weights (fixed within the solve) and gross outliers out.
    if (outer > 0) sel = Select(data, sol.state, corr, o, LaterSolveGates(o));
    CheckCounts(sel, data);
    stage.emplace(sol.state, corr);
    return BuildStage(data, &stage->s, &stage->c, sel, layout, o, &stage->built);
  };
  auto accept = [&](int outer, const StageOutcome& out) {
    sol.iterations += out.iterations;
    sol.termination = out.termination;
    if (!out.usable || !StateSane(stage->s, init)) {
      throw SolveFailure("selfcal: the solve diverged (" + sol.termination + ", " + out.message +
                             "); last state not saved as a calibration",
                         stage->s);
    }
    sol.state = stage->s;
    corr = stage->c;
    if (o.verbose) std::cerr << "selfcal: outer " << outer << ": " << out.report << "\n";
    stage.reset();
  };
  RunRobustStages(o.stages, settings, build, accept);
  Finish(data, first, layout, o, corr, uncertainty, num_threads, &sol);
  sol.seconds = watch.Seconds();
  return sol;
}

SreSolution SolveSreIncremental(const SreData& data, const RigState& init, const SreSolveOptions& o,
                                const std::function<void(const EpochEstimate&)>& on_epoch,
                                int num_threads) {
  o.Check();
  const Stopwatch watch;
  const FreeLayout layout = Layout(init, o.free_params);
  SreSolution sol;
  sol.state = init;
  std::vector<int> epochs;
  for (const Triplet& t : data.triplets) epochs.push_back(t.epoch);
  std::sort(epochs.begin(), epochs.end());
  epochs.erase(std::unique(epochs.begin(), epochs.end()), epochs.end());
  Corrections corr(NumEpochs(data), std::array<double, 6>{0, 0, 0, 0, 0, 0});
  const Selection first = Select(data, init, corr, o, FirstSolveGates(o));
  CheckCounts(first, data);
  // Each epoch's solve starts from the last one's solution: one tolerance for all.
  const StageSettings settings = SreStageSettings(o, 1e-7, 1e-7, num_threads);
  for (int k : epochs) {
    const Selection sel = k == epochs.front()
                              ? Select(data, sol.state, corr, o, FirstSolveGates(o, k))
                              : Select(data, sol.state, corr, o, LaterSolveGates(o, k));
    if (sel.sre.empty()) continue;
    Built built;
    RigState s = sol.state;
    Corrections c = corr;
    const StageOutcome out =
        SolveStage(BuildStage(data, &s, &c, sel, layout, o, &built), settings, true);
    sol.iterations += out.iterations;
    sol.termination = out.termination;
    if (!out.usable || !StateSane(s, init)) {
      std::ostringstream m;
      m << "selfcal: the incremental solve diverged at epoch " << k << " (" << sol.termination
        << ")";
      throw SolveFailure(m.str(), s);
    }
    sol.state = s;
    corr = c;
    if (on_epoch) on_epoch({k, static_cast<int>(sel.sre.size()), s});
  }
  Finish(data, first, layout, o, corr, true, num_threads, &sol);
  sol.seconds = watch.Seconds();
  return sol;
}

std::vector<double> SreResiduals(const SreData& data, const RigState& s) {
  std::vector<double> out;
  for (const Triplet& t : data.triplets) {
    double q[6];
    for (int i = 0; i < 3; ++i) {
      q[2 * i] = t.obs[i].q.x();
      q[2 * i + 1] = t.obs[i].q.y();
    }
    double r;
    const double* none = nullptr;
    if (!SreResidual(s.lens, s.left.data(), s.right.data(), s.rotation, s.baseline_dir,
                     s.baseline_length, s.baseline_sign, t.obs, q, none, none, none, s.timing,
                     s.right_warp, &r))
      r = std::nan("");
    out.push_back(r);
  }
  return out;
}

std::vector<double> CoplanarityResiduals(const SreData& data, const RigState& s) {
  std::vector<double> out;
  for (const StereoMatch& m : data.stereo_matches) {
    const double q[4] = {m.ql.x(), m.ql.y(), m.qr.x(), m.qr.y()};
    double r;
    if (!CoplanarityResidual(s.lens, s.left.data(), s.right.data(), s.rotation, s.baseline_dir,
                             s.baseline_length, s.baseline_sign, q, s.timing, s.right_warp,
                             MotionOf(data, m.epoch), &r))
      r = std::nan("");
    out.push_back(r);
  }
  return out;
}

}  // namespace stereocal::selfcal
