// stereocal selfcal --method epipolar: session + initial CALDIR -> CALDIR (epipolar_calibrator.h).
#include "selfcal/epipolar_calibrator.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/select.h"
#include "core/session.h"
#include "core/timer.h"
#include "selfcal/calibration_run.h"
#include "selfcal/nav_scale_check.h"
#include "selfcal/observability.h"

namespace stereocal::selfcal {

namespace {

constexpr const char* kEpipolarMethodDetail =
    "epipolar self-calibration: coplanarity of stereo matches (px), relative rotation and "
    "right/left focal ratio (optionally right principal point), the rest held at the initial "
    "calibration; Ceres LM with robust loss and quadratic priors; no navigation";
constexpr const char* kEpipolarCovarianceNote =
    "(data information + prior information)^-1 of the free parameters, scaled by max(1, "
    "a posteriori variance factor), plus the consider covariance G C_h G^T of the held parameters "
    "(G: the estimate's sensitivity to them, C_h: the prior calibration's covariance with the "
    "drift at sea; observability.consider_sigma); roll pitch yaw in radians (left_from_right = "
    "Ry(yaw) "
    "Rx(pitch) Rz(roll)); right.focal_ratio = right.fy / left.fy (right.fx keeps its "
    "fx/fy); everything else is held at the initial calibration, and state.sigma gives it the "
    "initial calibration's 1-sigma with the drift at sea (epipolar_consider.h; 0 without a prior)";

// --- phase 1: options and the prior -----------------------------------------------------------

EpipolarSolveOptions MakeEpipolarSolveOptions(const SelfCalibrationOptions& opt) {
  EpipolarSolveOptions so;
  so.free_params = ParseEpipolarFree(opt.free);
  so.robust = RobustLoss::Parse(opt.robust);
  so.pixel_sigma = opt.solve.pixel_sigma;
  so.systematic_px = opt.solve.systematic_px;
  so.hold = opt.solve.hold_unsupported;
  return so;
}

// Prior of the epipolar state from a CALDIR's calibration.json (PriorFromCalibrationInfo: the
// reference's own 1-sigma in quadrature with the documented drift). The focal ratio's relative
// sigma is both focal lengths' relative sigmas in quadrature.
void SetPrior(const Calibration& pc, EpipolarSolveOptions* so) {
  const RigState mean = RigState::FromRig(pc.rig);
  const CalibrationInfo info = ParseCalibrationInfo(pc.info);
  const PriorSpec p = PriorFromCalibrationInfo(
      info, mean, {"roll", "pitch", "yaw", "left.fy", "right.fy", "right.cx", "right.cy"});
  so->prior_mean = EpipolarStateFromRig(pc.rig);
  for (const char* n : {"roll", "pitch", "yaw", "right.cx", "right.cy"})
    so->prior_sigma[n] = p.sigma.at(n);
  std::vector<int> free_index;
  const auto& names = EpipolarParamNames();
  for (const std::string& n : so->free_params)
    free_index.push_back(
        static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin()));
  so->held = HeldUncertaintyFromCalibration(info, mean, EpipolarHeldNames(mean.lens, free_index));
  so->prior_sigma["right.focal_ratio"] =
      so->prior_mean[kEpiFocalRatio] *
      std::hypot(p.sigma.at("left.fy") / mean.left[1], p.sigma.at("right.fy") / mean.right[1]);
}

// --- phase 2: stereo matches ------------------------------------------------------------------

struct EpipolarMatches {
  StereoMatchBuild build;
  std::vector<StereoMatch> solve;      // of the solve pairs
  std::vector<HeldOutMatch> held_out;  // of every 5th pair, for the acceptance test
  int injected = 0;                    // --inject-outliers
};

EpipolarMatches MatchPairs(const SelfCalibrationOptions& opt, const StereoRig& rig,
                           const std::vector<StereoPairFiles>& pairs) {
  std::vector<StereoEpoch> epochs(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    epochs[i].left_path = pairs[i].left_path;
    epochs[i].right_path = pairs[i].right_path;
  }
  EpipolarMatches m;
  m.build = BuildStereoMatches(epochs, rig, opt.matching, opt.num_threads);
  if (opt.inject_outliers > 0)
    m.injected =
        OutlierInjector(opt.inject_outliers, opt.inject_seed, rig.left.width, rig.left.height)
            .Inject(&m.build.matches);
  for (const StereoMatch& s : m.build.matches) {
    if (opt.acceptance && IsHeldOut(s.epoch))
      m.held_out.push_back({s.epoch, s.ql, s.qr});
    else
      m.solve.push_back(s);
  }
  if (opt.verbose)
    std::cerr << "selfcal epipolar: " << pairs.size() << " stereo pairs, " << m.solve.size()
              << " matches to solve, " << m.held_out.size() << " held out; features "
              << m.build.features_seconds << " s, matching " << m.build.matching_seconds << " s\n";
  return m;
}

// --- phase 3: solve and acceptance --------------------------------------------------------------

struct EpipolarSolve {
  EpipolarSolution solution;
  std::vector<EpipolarEpoch> estimates;  // incremental mode
  StereoRig rig;                         // the initial rig with the solution
};

EpipolarSolve SolveMatches(const SelfCalibrationOptions& opt, const EpipolarSolveOptions& so,
                           const std::vector<StereoMatch>& matches, const StereoRig& initial) {
  EpipolarSolve out;
  if (opt.mode == RunMode::kBatch)
    out.solution = SolveEpipolar(matches, initial, so, opt.num_threads);
  else
    out.solution = SolveEpipolarIncremental(
        matches, initial, so, [&](const EpipolarEpoch& e) { out.estimates.push_back(e); },
        opt.num_threads);
  out.rig = RigFromEpipolarState(initial, out.solution.x);
  return out;
}

// The do-no-harm test on the held-out pairs, every free parameter's move against the 1-sigma the
// data support (none with --no-acceptance: then every pair was solved on).
Acceptance Accept(const SelfCalibrationOptions& opt, const EpipolarSolve& solved,
                  const std::vector<HeldOutMatch>& held_out, const StereoRig& initial) {
  if (!opt.acceptance) return AcceptanceSwitchedOff();
  const EpipolarSolution& sol = solved.solution;
  const std::array<double, kEpipolarStateSize> x0 = EpipolarStateFromRig(initial);
  std::vector<ParameterMove> moves;
  const auto& names = EpipolarParamNames();
  for (const CoordinateSupport& r : sol.observability) {
    const int k = static_cast<int>(std::find(names.begin(), names.end(), r.name) - names.begin());
    moves.push_back(
        {r.name, sol.x[k] - x0[k], DataSupportedMoveSigma(r.prior_sigma, WithSystematic(r))});
  }
  return TestAcceptance(held_out, initial, solved.rig, moves);
}

// The injected checks and, when the session has navigation, the held-out scale restraints against
// it (nav_scale_check.h): the solve uses no navigation, the acceptance may. Returns true when the
// yaw moved beyond the yaw tolerance with no check to decide it (a reason now).
// The checks of `updated` into the acceptance. Returns why the yaw should be held and the rest
// solved again (empty: it need not): it moved with no check that decided it, or a check
// contradicts it.
std::string AddIndependentChecks(const SelfCalibrationOptions& opt, const RunInputs& in,
                                 const StereoRig& updated, Acceptance* a) {
  IndependentChecks checks = opt.independent_checks;
  if (auto nav = NavScaleCheckForSession(in.session, in.pairs, in.init.rig, opt))
    checks.push_back(nav);
  a->AddChecks(RunIndependentChecks(checks, in.init.rig, updated, opt.check_tolerances));
  const double yaw_move_deg =
      (EpipolarStateFromRig(updated)[kEpiYaw] - EpipolarStateFromRig(in.init.rig)[kEpiYaw]) *
      kRadToDeg;
  if (a->RequireCheckedMove(
          "yaw", yaw_move_deg, opt.check_tolerances.yaw_deg, "deg",
          "the epipolar method sees it only through the x y pattern of the vertical disparity, "
          "which a warp of the rectified images mimics (docs/epipolar.md)"))
    return "it moved beyond the yaw tolerance and no independent check decided the yaw";
  for (const CheckResult& c : a->checks)
    if (c.quantity == "yaw" && c.Contradicts())
      return "it moved beyond the yaw tolerance and " + c.name + " contradicts the move";
  return "";
}

// The solve and its do-no-harm test. A yaw that moved with no check to decide it is held at the
// initial calibration and the rest solved and tested again, so that the rotation's other
// coordinates and the focal ratio can still be published (docs/epipolar.md "A yaw move needs a
// check that decided the yaw").
struct JudgedSolve {
  EpipolarSolveOptions so;
  EpipolarSolve solved;
  Acceptance acceptance;
  double checks_seconds = 0;
  std::string yaw_held_because;  // empty: the yaw was not held by the checks
};

JudgedSolve SolveAndJudge(const SelfCalibrationOptions& opt, const RunInputs& in,
                          const EpipolarMatches& matches, EpipolarSolveOptions so) {
  JudgedSolve j;
  for (;;) {
    j.so = so;
    j.solved = SolveMatches(opt, so, matches.solve, in.init.rig);
    j.acceptance = Accept(opt, j.solved, matches.held_out, in.init.rig);
    if (!opt.acceptance) return j;
    const Stopwatch watch;
    const std::string hold_yaw = AddIndependentChecks(opt, in, j.solved.rig, &j.acceptance);
    j.checks_seconds += watch.Seconds();
    auto yaw = std::find(so.free_params.begin(), so.free_params.end(), "yaw");
    if (hold_yaw.empty() || yaw == so.free_params.end() || so.free_params.size() == 1) return j;
    j.yaw_held_because = hold_yaw;
    if (opt.verbose) std::cerr << "selfcal: holding yaw, solving again: " << hold_yaw << "\n";
    so.free_params.erase(yaw);
    if (in.prior) SetPrior(*in.prior, &so);  // the held yaw's uncertainty goes into the consider
  }
}

// --- phase 4: calibration.json ------------------------------------------------------------------

// 'state' in selfcal's parameter names (so eval, the report and the bench read it as they read
// SRE's), with right.focal_ratio added. A held parameter's sigma is its uncertainty as held (the
// prior calibration's with the drift at sea, epipolar_consider.h), not 0: the value is not known
// better for not being estimated. right.fy = left.fy x ratio carries both (right.fx with its
// aspect).
CalibrationState EpipolarCalibrationState(const StereoRig& rig, const EpipolarSolution& sol,
                                          const HeldUncertainty& held) {
  const RigState s = RigState::FromRig(rig);
  auto held_sigma = [&](const std::string& name) {
    for (size_t i = 0; i < held.names.size(); ++i)
      if (held.names[i] == name)
        return std::sqrt(std::max(0.0, held.covariance(static_cast<int>(i), static_cast<int>(i))));
    return 0.0;
  };
  CalibrationState st;
  const double sr = sol.sigma.count("right.focal_ratio") ? sol.sigma.at("right.focal_ratio") : 0;
  const double ratio = sol.x[kEpiFocalRatio];
  const double right_fy_sigma = std::hypot(sr * s.left[1], ratio * held_sigma("left.fy"));
  for (const ParamRef& p : AllParams(s.lens)) {
    if (IsNuisanceBlock(p.block)) continue;  // no time offsets nor warp in this method
    st.names.push_back(p.name);
    st.values.push_back(GetParam(s, p));
    double sg = sol.sigma.count(p.name) ? sol.sigma.at(p.name) : held_sigma(p.name);
    if (p.name == "right.fy") sg = right_fy_sigma;
    if (p.name == "right.fx") sg = right_fy_sigma * s.right[0] / s.right[1];
    st.sigma.push_back(sg);
  }
  st.names.push_back("right.focal_ratio");
  st.values.push_back(ratio);
  st.sigma.push_back(sr);
  SetSolvedState(sol.free_params, sol.covariance, kEpipolarCovarianceNote, sol.variance_factor,
                 s.baseline_length, &st);
  return st;
}

Observability EpipolarObservability(const EpipolarSolution& sol) {
  Observability o;
  o.support = sol.observability;
  // The solver names the weakest direction in words only.
  if (!sol.weakest_direction.empty()) o.weakest.push_back({"", sol.weakest_direction, {}, {}});
  o.not_observable = {"common focal scale (left and right focal lengths together)",
                      "baseline length",
                      "baseline direction against the rotation (held at the initial calibration)"};
  o.structured_residual_px = sol.structured_residual_px;
  o.systematic_floor_px = sol.systematic_floor_px;
  o.note =
      "coplanarity of stereo matches sees the relative rotation, the right/left focal ratio "
      "and the right principal point (the latter nearly degenerate with yaw and pitch); "
      "data_sigma: from the data alone; systematic_sigma: the move the systematic floor "
      "(systematic_floor_px: --systematic-px or the residuals' structure beyond the model, "
      "structured_residual_px, whichever is larger) could cause; split_sigmas: the largest "
      "disagreement of the estimates from complementary halves (split) of the matches (a "
      "diagnostic); consider_sigma: the held parameters' share; held_by_prior (held_reason): "
      "hypot(data_sigma, systematic_sigma) > prior_sigma; a held parameter stays at the prior and "
      "the rest is solved again";
  return o;
}

nlohmann::json EpipolarOptionsJson(const SelfCalibrationOptions& opt,
                                   const EpipolarSolveOptions& so, const EpipolarRunOptions& run,
                                   int frames, int pairs_used, int injected) {
  nlohmann::json j = {{"mode", NameOf(RunModeNames(), opt.mode)},
                      {"features", NameOf(FeatureKindNames(), opt.matching.features)},
                      {"detect_scale", opt.matching.detect_scale},
                      {"refine_window_px", opt.matching.refine_window_px},
                      {"free", opt.free},
                      {"robust", so.robust.ToString()},
                      {"ransac", opt.matching.ransac},
                      {"frames", frames},
                      {"pairs_used", pairs_used},
                      {"max_pairs", run.max_pairs},
                      {"pixel_sigma_px", so.pixel_sigma},
                      {"held_out_every", kHeldOutEvery}};
  if (opt.inject_outliers > 0)
    j["injected_outliers"] = {
        {"fraction", opt.inject_outliers}, {"seed", opt.inject_seed}, {"stereo_matches", injected}};
  return j;
}

nlohmann::json EpipolarResultsJson(const EpipolarSolution& sol, const EpipolarMatches& m) {
  return {{"residuals",
           {{"coplanarity_before", {{"median_abs_raw", sol.median_abs_before_px}}},
            {"coplanarity_after",
             {{"count", sol.inliers},
              {"median_abs_raw", sol.median_abs_after_px},
              {"rms_raw", sol.rms_after_px}}},
            {"units", "px (coplanarity, epipolar_cost.h), inliers"}}},
          {"matches",
           {{"stereo", static_cast<int>(m.build.matches.size())},
            {"solve", static_cast<int>(m.solve.size())},
            {"held_out", static_cast<int>(m.held_out.size())},
            {"used", sol.used},
            {"inliers", sol.inliers}}},
          {"features_total", m.build.features_total},
          {"solver", {{"iterations", sol.iterations}, {"termination", sol.termination}}}};
}

// epochs.csv: EpipolarEpoch::epoch is the stereo pair's index in `pairs`; the filter updates on
// every solve pair in order, so the k-th estimate is solve epoch k.
std::string EpipolarEpochsCsv(const std::vector<EpipolarEpoch>& epochs,
                              const std::vector<StereoPairFiles>& pairs,
                              const std::vector<std::string>& free) {
  std::vector<EpochRow> rows;
  for (size_t k = 0; k < epochs.size(); ++k) {
    const EpipolarEpoch& e = epochs[k];
    EpochRow r{static_cast<int>(k), e.epoch, pairs[e.epoch].t_ns, e.matches, {}, {}};
    r.values.assign(e.x.begin(), e.x.end());
    for (const std::string& n : free) r.sigma.push_back(e.sigma.at(n));
    rows.push_back(r);
  }
  return EpochsCsv(EpipolarParamNames(), free, rows);
}

}  // namespace

EpipolarCalibrationResult RunEpipolarCalibration(const SelfCalibrationOptions& requested,
                                                 const EpipolarRunOptions& run) {
  const SelfCalibrationOptions& opt = requested;
  if (run.max_pairs < 0 || run.max_pairs == 1) throw InputError("--max-pairs: must be 0 or >= 2");
  const Stopwatch total;
  CheckOutputFree(opt.out, opt.force);
  EpipolarSolveOptions so = MakeEpipolarSolveOptions(opt);
  // No navigation and no camera mounting: stereo matches only.
  const RunInputs in = LoadRunInputs(opt);
  if (in.prior)
    SetPrior(*in.prior, &so);
  else
    so.prior_enabled = false;
  so.Check();
  // Batch: a few evenly spaced pairs suffice (EpipolarRunOptions); incremental follows every one.
  const std::vector<StereoPairFiles> pairs =
      opt.mode == RunMode::kBatch ? SelectEvenly(in.pairs, run.max_pairs) : in.pairs;
  const EpipolarMatches matches = MatchPairs(opt, in.init.rig, pairs);
  const JudgedSolve judged = SolveAndJudge(opt, in, matches, so);
  so = judged.so;
  const EpipolarSolve& solved = judged.solved;
  const EpipolarSolution& sol = solved.solution;

  EpipolarCalibrationResult res;
  res.acceptance = judged.acceptance;
  const double checks_seconds = judged.checks_seconds;
  if (!judged.yaw_held_because.empty())
    res.acceptance.notes.push_back(
        "yaw held at the initial calibration: " + judged.yaw_held_because +
        " (the rest was solved and tested again)");
  res.acceptance.Recommend(opt.init);
  res.info = SelfcalInfoHeader("epipolar", kEpipolarMethodDetail, in.init.rig.left.lens, opt);
  res.info.options = EpipolarOptionsJson(opt, so, run, static_cast<int>(in.pairs.size()),
                                         static_cast<int>(pairs.size()), matches.injected);
  res.info.state = EpipolarCalibrationState(solved.rig, sol, so.held);
  res.info.observability = ToJson(EpipolarObservability(sol));
  SetVerdict(res.acceptance, &res.info);
  res.info.extra = EpipolarResultsJson(sol, matches);
  res.info.extra["relative_deg"] = RelativeDegJson(RigState::FromRig(solved.rig));
  res.info.timings_s = {{"features", matches.build.features_seconds},
                        {"matching", matches.build.matching_seconds},
                        {"solve", sol.seconds},
                        {"independent_checks", checks_seconds},
                        {"total", total.Seconds()}};
  WriteSelfcalCalDir(opt, solved.rig, res.info,
                     opt.mode == RunMode::kIncremental
                         ? EpipolarEpochsCsv(solved.estimates, pairs, sol.free_params)
                         : std::string());
  ReportVerdict(res.acceptance, opt.init);
  res.solution = sol;
  return res;
}

}  // namespace stereocal::selfcal
