#include "selfcal/self_calibrator.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <utility>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/navigation.h"
#include "core/session.h"
#include "core/timer.h"
#include "selfcal/calibration_run.h"
#include "selfcal/nav_scale_check.h"
#include "selfcal/observability.h"

namespace stereocal::selfcal {

namespace fs = std::filesystem;

const OptionNames<RunMode>& RunModeNames() {
  static const OptionNames<RunMode> names = {{"batch", RunMode::kBatch},
                                             {"incremental", RunMode::kIncremental}};
  return names;
}

const OptionNames<FocalPriorForm>& FocalPriorNames() {
  static const OptionNames<FocalPriorForm> names = {{"structured", FocalPriorForm::kStructured},
                                                    {"independent", FocalPriorForm::kIndependent}};
  return names;
}

void SelfCalibrationOptions::Check() const {
  if (session.empty()) throw InputError("selfcal: --session is required");
  if (init.empty()) throw InputError("selfcal: --init is required");
  if (out.empty()) throw InputError("selfcal: --out is required");
  if (frames < 0) throw InputError("--frames: must be >= 0");
  if (temporal_gap != "auto") {
    try {
      size_t used = 0;
      const int g = std::stoi(temporal_gap, &used);
      if (used != temporal_gap.size() || g < 1) throw std::invalid_argument("bad");
    } catch (const std::exception&) {
      throw InputError("--temporal-gap: '" + temporal_gap + "' is not a positive integer or auto");
    }
  }
  if (!(inject_outliers >= 0 && inject_outliers < 1))
    throw InputError("--inject-outliers: fraction must be in [0, 1)");
  if (!(solve.systematic_px >= 0 && std::isfinite(solve.systematic_px)))
    throw InputError("--systematic-px: must be a finite number >= 0");
  NavErrorModel check;
  for (const std::string& kv : nav_error) check.Apply(kv);  // bad values fail before any work
  if (!(nav_scale_sigma_pct > 0 && std::isfinite(nav_scale_sigma_pct)))
    throw InputError("--nav-scale-sigma-pct: must be a finite number > 0");
  check_tolerances.Check();
  matching.Check();
}

PriorSpec PriorFromCalibrationInfo(const CalibrationInfo& info, const RigState& mean,
                                   const std::vector<std::string>& free_params,
                                   bool structured_focal) {
  PriorSpec p;
  p.enabled = true;
  p.mean = mean;
  std::map<std::string, double> ref_sigma;
  if (info.state) {
    for (size_t i = 0; i < info.state->names.size(); ++i)
      ref_sigma[SelfcalNameOfReference(info.state->names[i]).first] = info.state->sigma[i];
  }
  auto ref_of = [&](const std::string& n) {
    auto it = ref_sigma.find(n);
    return it != ref_sigma.end() && std::isfinite(it->second) ? it->second : 0.0;
  };
  for (const std::string& n : free_params) {
    const double drift = DefaultDriftSigma(n, mean);
    const double ref = ref_of(n);
    p.sigma[n] = std::sqrt(drift * drift + ref * ref);
  }
  // The four focal lengths: common scale, right/left ratio and pixel aspects (focal_prior.h).
  if (structured_focal) {
    p.focal = MakeFocalPrior(
        mean, {ref_of("left.fx") / mean.left[0], ref_of("left.fy") / mean.left[1],
               ref_of("right.fx") / mean.right[0], ref_of("right.fy") / mean.right[1]});
  }
  return p;
}

namespace {

// Fewer triplets than this in a constellation in use: the images did not match (featureless or
// unrelated), refused before the solve with the stage counts.
constexpr long kMinTripletsPerConstellation = 10;

constexpr const char* kSreMethodDetail =
    "SRE self-calibration: scale restraint (log range ratio) per triplet + coplanarity per "
    "stereo match, "
    "first-order whitening, Ceres LM with robust loss on data, quadratic priors";
constexpr const char* kSreCovarianceNote =
    "ceres::Covariance of the final whitened problem (free parameters, covariance_names order), "
    "scaled by "
    "max(1, a posteriori variance factor); roll pitch yaw in radians: left_from_right = Ry(yaw) "
    "Rx(pitch) "
    "Rz(roll); ty tz: right camera centre in the left frame, metres; baseline length held fixed; "
    "fixed "
    "parameters have sigma 0";

nlohmann::json StatsJson(const ResidualStats& s) {
  return {{"count", s.count},
          {"rms_whitened", s.rms_whitened},
          {"median_abs_whitened", s.median_abs_whitened},
          {"rms_raw", s.rms_raw},
          {"median_abs_raw", s.median_abs_raw}};
}

void SaveFailed(const std::string& out, const RigState& last, const std::string& message) {
  const std::string dir = out + ".failed";
  std::error_code ec;
  fs::create_directories(dir, ec);
  nlohmann::json j;
  j["status"] = "failed";
  j["message"] = message;
  j["note"] = "last state of a failed self-calibration: NOT a calibration";
  for (const ParamRef& p : AllParams(last.lens)) j["values"][p.name] = GetParam(last, p);
  std::ofstream f(dir + "/last_state.json");
  f << j.dump(2) << "\n";
}

void ParseConstellations(const std::string& spec, bool (*out)[kNumConstellations]) {
  (*out)[0] = (*out)[1] = false;
  std::stringstream ss(spec);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    if (tok == "sre1")
      (*out)[0] = true;
    else if (tok == "sre2")
      (*out)[1] = true;
    else if (!tok.empty())
      throw InputError("--constellations: '" + tok + "' is not sre1 or sre2");
  }
  if (!(*out)[0] && !(*out)[1]) throw InputError("--constellations: none selected");
}

// --- phase 1: inputs ------------------------------------------------------------------------

// The shared inputs with what the SRE needs beyond them: the own-ship navigation (run.pairs keeps
// the stereo pairs it covers) and the camera mounting.
struct SreInputs {
  RunInputs run;
  NavTrack nav;
  Rigid3 body_from_cam0;
};

// A pair outside the navigation's time span has no pose (NavTrack does not extrapolate): it is left
// out with a warning, as `stereocal inspect` counts the pairs nav0 covers: a recording's streams
// rarely start and end together, and refusing the whole session for one end pair helps no one.
void LeaveOutPairsOutsideNav(const SelfCalibrationOptions& opt, const NavTrack& nav,
                             std::vector<StereoPairFiles>* pairs) {
  const size_t total = pairs->size();
  const auto first_outside = std::stable_partition(
      pairs->begin(), pairs->end(), [&](const StereoPairFiles& p) { return nav.Covers(p.t_ns); });
  const std::vector<StereoPairFiles> outside(first_outside, pairs->end());
  pairs->erase(first_outside, pairs->end());
  std::ostringstream s;
  s << "navigation covers [" << nav.begin_ns() << ", " << nav.end_ns() << "] ns, " << pairs->size()
    << " of " << total << " stereo pairs";
  if (pairs->size() < 2) {
    throw FileError(opt.session + "/nav0/data.csv",
                    s.str() + "; selfcal needs at least 2 pairs inside it (first outside: " +
                        outside.front().left_path + " at " + std::to_string(outside.front().t_ns) +
                        " ns)");
  }
  if (!outside.empty()) {
    std::cerr << "selfcal: warning: " << s.str() << "; left out " << outside.size()
              << " pair(s), first " << outside.front().left_path << " at " << outside.front().t_ns
              << " ns\n";
  }
}

SreInputs LoadSreInputs(const SelfCalibrationOptions& opt) {
  RunInputs run = LoadRunInputs(opt);
  const SessionInfo& si = run.session.info();
  if (!run.session.HasNav())
    throw FileError(opt.session, "has no navigation (nav0/data.csv); selfcal needs own-ship nav");
  if (!si.body_from_cam0)
    throw FileError(opt.session + "/session.yaml",
                    "body_from_cam0 (camera mounting) is missing; selfcal needs it");
  NavTrack nav = run.session.LoadNav();
  LeaveOutPairsOutsideNav(opt, nav, &run.pairs);
  const Rigid3 body_from_cam0 = *si.body_from_cam0;
  return {std::move(run), std::move(nav), body_from_cam0};
}

// --- phase 2: epochs and the temporal gap ----------------------------------------------------

struct SreEpochs {
  FrameSplit split;  // stereo pair indices: solve, held out for the acceptance test
  std::vector<StereoEpoch> all, solve, held_out;  // all: every pair, in order
  int gap = 1;                                    // epochs between temporal partners
};

}  // namespace

int TemporalGap(const SelfCalibrationOptions& opt, const std::vector<StereoEpoch>& epochs) {
  if (opt.temporal_gap != "auto") return std::stoi(opt.temporal_gap);
  const int n = static_cast<int>(epochs.size());
  int gap = 1;
  for (gap = 1; gap < std::min(opt.max_auto_gap, n - 1); ++gap) {
    std::vector<double> d;
    for (int k = gap; k < n; ++k)
      d.push_back((epochs[k].pose.left_in_nav - epochs[k - gap].pose.left_in_nav).norm());
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    if (d[d.size() / 2] >= opt.min_motion_m) break;
  }
  return gap;
}

namespace {

// The left camera's velocity and angular velocity (navigation frame) at t_ns: central
// differences of the navigation over +-0.5 s (one-sided at the ends of the track). A shorter
// window differentiates the GNSS position jitter, a longer one flattens the wave motion
// (docs/selfcal.md "Time offsets"). For the time offsets (rig_state.h TimingOffset), which need
// the motion to first order only.
void SetMotion(const NavTrack& nav, const Rigid3& body_from_cam0, int64_t t_ns, EpochPose* pose) {
  constexpr int64_t kHalfStepNs = 500'000'000;
  const int64_t a = nav.Covers(t_ns - kHalfStepNs) ? t_ns - kHalfStepNs : t_ns;
  const int64_t b = nav.Covers(t_ns + kHalfStepNs) ? t_ns + kHalfStepNs : t_ns;
  if (b <= a) return;
  const double dt = 1e-9 * static_cast<double>(b - a);
  const Rigid3 pa = nav.NavFromBody(a) * body_from_cam0, pb = nav.NavFromBody(b) * body_from_cam0;
  pose->velocity = (pb.translation - pa.translation) / dt;
  const Eigen::AngleAxisd turn(pb.RotationMatrix() * pa.RotationMatrix().transpose());
  pose->angular_velocity = turn.axis() * (turn.angle() / dt);
}

}  // namespace

std::vector<StereoEpoch> NavEpochs(const NavTrack& nav, const Rigid3& body_from_cam0,
                                   const std::vector<StereoPairFiles>& pairs) {
  std::vector<StereoEpoch> epochs;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Rigid3 nav_from_left = nav.NavFromBody(pairs[i].t_ns) * body_from_cam0;
    if (i == 0) origin = nav_from_left.translation;
    StereoEpoch epoch;
    epoch.left_path = pairs[i].left_path;
    epoch.right_path = pairs[i].right_path;
    epoch.pose.nav_from_left_rot = nav_from_left.RotationMatrix();
    epoch.pose.left_in_nav = nav_from_left.translation - origin;  // small numbers
    SetMotion(nav, body_from_cam0, pairs[i].t_ns, &epoch.pose);
    epochs.push_back(epoch);
  }
  return epochs;
}

namespace {

// Every stereo pair with the left camera's pose from the navigation; every 5th pair is held back
// from the solve for the acceptance test (acceptance.h) unless it is switched off.
SreEpochs MakeEpochs(const SelfCalibrationOptions& opt, const SreInputs& in) {
  const std::vector<StereoPairFiles>& pairs = in.run.pairs;
  SreEpochs e;
  if (opt.acceptance) {
    e.split = SplitFrames(static_cast<int>(pairs.size()));
  } else {
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) e.split.solve.push_back(i);
  }
  e.all = NavEpochs(in.nav, in.body_from_cam0, pairs);
  for (size_t i = 0; i < e.all.size(); ++i)
    (opt.acceptance && IsHeldOut(static_cast<int>(i)) ? e.held_out : e.solve).push_back(e.all[i]);
  if (e.solve.size() < 2) throw FileError(opt.session, "needs at least 2 stereo pairs to solve on");
  e.gap = TemporalGap(opt, e.solve);
  return e;
}

// --- phase 3: solve options and the prior -----------------------------------------------------

SreSolveOptions MakeSolveOptions(const SelfCalibrationOptions& opt, const SreInputs& in,
                                 const RigState& state0) {
  SreSolveOptions so = opt.solve;
  so.free_params = ParseFreeParams(state0.lens, opt.free);
  so.robust = RobustLoss::Parse(opt.robust);
  so.whiten = opt.whiten;
  so.verbose = opt.verbose;
  so.nav_error = NavErrorModel::FromNav(in.nav);
  for (const std::string& kv : opt.nav_error) so.nav_error.Apply(kv);
  if (!in.run.prior) {
    so.prior.enabled = false;
  } else {
    so.prior = PriorFromCalibrationInfo(ParseCalibrationInfo(in.run.prior->info),
                                        RigState::FromRig(in.run.prior->rig), so.free_params,
                                        opt.focal_prior == FocalPriorForm::kStructured);
  }
  return so;
}

// --- phase 4: triplets and stereo matches -------------------------------------------------------

struct SreTriplets {
  TripletBuild build;
  int injected_triplets = 0, injected_stereo_matches = 0;  // --inject-outliers
};

void CheckTripletCounts(const TripletBuild& tb, const bool (&use)[kNumConstellations]) {
  for (int c = 0; c < kNumConstellations; ++c) {
    if (use[c] && tb.counts[c].bucketed < kMinTripletsPerConstellation) {
      std::ostringstream s;
      s << "selfcal: too few triplets in constellation "
        << ConstellationName(static_cast<Constellation>(c)) << " (" << tb.counts[c].matched
        << " matched, " << tb.counts[c].verified << " verified, " << tb.counts[c].bucketed
        << " after bucketing; need >= " << kMinTripletsPerConstellation << ")";
      throw RuntimeFailure(s.str());
    }
  }
}

void PrintTripletCounts(const TripletBuild& tb) {
  for (int c = 0; c < kNumConstellations; ++c)
    std::cerr << "selfcal: " << ConstellationName(static_cast<Constellation>(c)) << ": "
              << tb.counts[c].matched << " matched, " << tb.counts[c].verified << " verified, "
              << tb.counts[c].bucketed << " bucketed\n";
  std::cerr << "selfcal: features " << tb.features_seconds << " s, matching " << tb.matching_seconds
            << " s\n";
}

SreTriplets BuildSreData(const SelfCalibrationOptions& opt, const RunInputs& in,
                         const SreEpochs& epochs, const bool (&use)[kNumConstellations]) {
  if (opt.verbose)
    std::cerr << "selfcal: " << epochs.solve.size() << " stereo pairs, temporal gap " << epochs.gap
              << "\n";
  SreTriplets t;
  t.build =
      BuildTriplets(epochs.solve, in.init.rig, epochs.gap, use, opt.matching, opt.num_threads);
  for (int i : epochs.split.solve)
    t.build.data.epoch_time_s.push_back(1e-9 *
                                        static_cast<double>(in.pairs[i].t_ns - in.pairs[0].t_ns));
  for (const StereoEpoch& e : epochs.solve) t.build.data.epoch_poses.push_back(e.pose);
  CheckTripletCounts(t.build, use);
  if (opt.verbose) PrintTripletCounts(t.build);
  if (opt.inject_outliers > 0) {
    OutlierInjector injector(opt.inject_outliers, opt.inject_seed, in.init.rig.left.width,
                             in.init.rig.left.height);
    t.injected_triplets = injector.Inject(&t.build.data.triplets);
    t.injected_stereo_matches = injector.Inject(&t.build.data.stereo_matches);
    if (opt.verbose)
      std::cerr << "selfcal: injected outliers into " << t.injected_triplets << " triplets and "
                << t.injected_stereo_matches << " stereo matches\n";
  }
  return t;
}

// --- phase 5: solve -----------------------------------------------------------------------------

struct SreSolve {
  SreSolution solution;
  std::vector<EpochEstimate> estimates;  // incremental mode
  // Non-empty: the data cannot support a solve (the solver's reason); `solution` is then the
  // initial state with the prior's uncertainty (UnsolvedSolution).
  std::string insufficient;
};

// What is known when the data support no estimate: the initial state, and as its uncertainty the
// prior's (the reference's own sigma with the drift since, PriorFromCalibrationInfo); the focal
// lengths' block from the structured prior's coordinates (focal_prior.h). Without a prior
// nothing is free and every sigma is 0 (the initial values, unchanged).
SreSolution UnsolvedSolution(const RigState& state0, const SreSolveOptions& so) {
  SreSolution sol;
  sol.state = state0;
  sol.termination = "not solved: insufficient data";
  if (!so.prior.enabled) return sol;
  sol.free_params = so.free_params;
  const int n = static_cast<int>(sol.free_params.size());
  sol.covariance = Eigen::MatrixXd::Zero(n, n);
  std::array<int, 4> focal_index = {-1, -1, -1, -1};  // left.fx, left.fy, right.fx, right.fy
  const char* const focal_names[4] = {"left.fx", "left.fy", "right.fx", "right.fy"};
  for (int i = 0; i < n; ++i) {
    for (int h = 0; h < 4; ++h)
      if (sol.free_params[i] == focal_names[h]) focal_index[h] = i;
    auto it = so.prior.sigma.find(sol.free_params[i]);
    const double sigma = it != so.prior.sigma.end() ? it->second : 0.0;
    sol.covariance(i, i) = sigma * sigma;
  }
  const bool structured =
      so.prior.focal.enabled &&
      std::all_of(focal_index.begin(), focal_index.end(), [](int i) { return i >= 0; });
  if (structured) {
    // Coordinates c = M log f: cov(log f) = M^-1 diag(sigma_c^2) M^-T, cov(f) = f cov(log f) f.
    const Eigen::Matrix4d m_inv = FocalCoordMatrix().inverse();
    Eigen::Vector4d var_c, f;
    for (int h = 0; h < 4; ++h) var_c[h] = so.prior.focal.sigma[h] * so.prior.focal.sigma[h];
    f << state0.left[0], state0.left[1], state0.right[0], state0.right[1];
    const Eigen::Matrix4d cov_log = m_inv * var_c.asDiagonal() * m_inv.transpose();
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        sol.covariance(focal_index[a], focal_index[b]) = f[a] * f[b] * cov_log(a, b);
  }
  for (int i = 0; i < n; ++i) sol.sigma[sol.free_params[i]] = std::sqrt(sol.covariance(i, i));
  return sol;
}

// Batch or incremental; a divergence leaves the last state in OUT.failed/last_state.json, never
// in OUT.
SreSolve Solve(const SelfCalibrationOptions& opt, const SreData& data, const RigState& state0,
               const SreSolveOptions& so) {
  SreSolve out;
  try {
    if (opt.mode == RunMode::kBatch) {
      out.solution = SolveSre(data, state0, so, opt.num_threads);
    } else {
      out.solution = SolveSreIncremental(
          data, state0, so, [&](const EpochEstimate& e) { out.estimates.push_back(e); },
          opt.num_threads);
    }
  } catch (const InsufficientData& e) {
    out.insufficient = e.what();
    out.solution = UnsolvedSolution(state0, so);
  } catch (const SolveFailure& f) {
    SaveFailed(opt.out, f.last_state, f.what());
    throw RuntimeFailure(std::string(f.what()) + " (last state in " + opt.out +
                         ".failed/last_state.json)");
  }
  return out;
}

// --- phase 6: acceptance ------------------------------------------------------------------------

// The verdict when the solver found too little data (InsufficientData): not accepted, the
// solver's message (without its "selfcal: " prefix) as the reason.
Acceptance NotSupported(const std::string& solver_message) {
  std::string why = solver_message;
  const std::string prefix = "selfcal: ";
  if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
  Acceptance a;
  a.reasons.push_back("the data cannot support a self-calibration: " + why);
  return a;
}

struct SreVerdict {
  Acceptance acceptance;
  double held_out_seconds = 0;  // matching the held-out pairs
  double checks_seconds = 0;    // the independent checks (independent_check.h)
};

// The do-no-harm test (acceptance.h) on the held-out frames: their stereo matches under the
// initial and the new calibration, and every supported coordinate's move against the 1-sigma
// the data support (focal lengths in the focal coordinates when their prior is structured).
SreVerdict Accept(const SelfCalibrationOptions& opt, const SreEpochs& epochs,
                  const StereoRig& initial, const RigState& state0, const SreSolve& solved) {
  SreVerdict v;
  if (!solved.insufficient.empty()) {
    v.acceptance = NotSupported(solved.insufficient);
    v.acceptance.AddChecks({});  // nothing was checked: say so
    return v;
  }
  const SreSolution& sol = solved.solution;
  if (!opt.acceptance) {
    v.acceptance = AcceptanceSwitchedOff();
    return v;
  }
  const std::vector<HeldOutMatch> matches =
      MatchHeldOut(epochs.held_out, epochs.split.held_out, initial, opt.matching, opt.num_threads,
                   &v.held_out_seconds);
  v.acceptance = TestAcceptance(matches, initial, sol.state.ToRig(), AcceptanceMoves(sol, state0));
  const Stopwatch watch;
  IndependentChecks checks = opt.independent_checks;
  checks.push_back(BuildNavScaleCheck(epochs.all, TemporalGap(opt, epochs.all), initial, opt));
  v.acceptance.AddChecks(
      RunIndependentChecks(checks, initial, sol.state.ToRig(), opt.check_tolerances));
  v.checks_seconds = watch.Seconds();
  return v;
}

// --- phase 7: calibration.json ------------------------------------------------------------------

nlohmann::json SreOptionsJson(const SelfCalibrationOptions& opt, const SreSolveOptions& so,
                              const SreEpochs& epochs, const SreTriplets& t) {
  // frames: the stereo pairs taken from the session, as in the epipolar method; pairs_used: those
  // solved on (the others are held out for the acceptance test).
  const int frames = static_cast<int>(epochs.split.solve.size() + epochs.split.held_out.size());
  const std::string nav_error_model =
      so.nav_prior == NavPriorForm::kGaussMarkov ? so.nav_error.ToString() : "white";
  nlohmann::json j = {{"mode", NameOf(RunModeNames(), opt.mode)},
                      {"features", NameOf(FeatureKindNames(), opt.matching.features)},
                      {"detect_scale", opt.matching.detect_scale},
                      {"refine_window_px", opt.matching.refine_window_px},
                      {"constellations", opt.constellations},
                      {"free", opt.free},
                      {"robust", so.robust.ToString()},
                      {"ransac", opt.matching.ransac},
                      {"whiten", opt.whiten},
                      {"temporal_gap", epochs.gap},
                      {"frames", frames},
                      {"pairs_used", static_cast<int>(epochs.solve.size())},
                      {"pixel_sigma_px", so.pixel_sigma},
                      {"motion_sigma_m", so.motion_sigma},
                      {"nav_prior", NameOf(NavPriorNames(), so.nav_prior)},
                      {"focal_prior", NameOf(FocalPriorNames(), opt.focal_prior)},
                      {"hold_unsupported", so.hold_unsupported},
                      {"systematic_px", so.systematic_px},
                      {"depth_split", so.depth_split},
                      {"depth_split_m", so.depth_split_m},
                      {"nav_error_model", nav_error_model},
                      {"bucket_px", opt.matching.bucket_px},
                      {"per_cell", opt.matching.per_cell}};
  if (opt.inject_outliers > 0)
    j["injected_outliers"] = {{"fraction", opt.inject_outliers},
                              {"seed", opt.inject_seed},
                              {"triplets", t.injected_triplets},
                              {"stereo_matches", t.injected_stereo_matches}};
  return j;
}

CalibrationState SreCalibrationState(const RigState& state0, const SreSolution& sol) {
  CalibrationState st;
  for (const ParamRef& p : AllParams(state0.lens)) {
    st.names.push_back(p.name);
    st.values.push_back(GetParam(sol.state, p));
    auto it = sol.sigma.find(p.name);
    st.sigma.push_back(it != sol.sigma.end() ? it->second : 0.0);
  }
  SetSolvedState(sol.free_params, sol.covariance, kSreCovarianceNote, sol.variance_factor,
                 state0.baseline_length, &st);
  // The time offsets and the right image's saddle are in the state, not in the camera models:
  // whoever reads the exported calibration must know that it does not undo them.
  std::vector<std::string> nuisance;
  for (const ParamRef& p : AllParams(state0.lens))
    if (IsNuisanceBlock(p.block)) nuisance.push_back(p.name);
  st.extra["not_in_camera_models"] = nuisance;
  return st;
}

nlohmann::json SreResidualsJson(const SreSolution& sol) {
  return {{"sre_before", StatsJson(sol.sre_before)},
          {"sre_after", StatsJson(sol.sre_after)},
          {"coplanarity_before", StatsJson(sol.coplanarity_before)},
          {"coplanarity_after", StatsJson(sol.coplanarity_after)},
          {"epipolar_px",
           {{"stereo_median", sol.epipolar_stereo_px[0]},
            {"stereo_p99", sol.epipolar_stereo_px[1]},
            {"temporal_median", sol.epipolar_temporal_px[0]},
            {"temporal_p99", sol.epipolar_temporal_px[1]},
            {"note",
             "distance of the used triplets' stereo / temporal pairs from their "
             "epipolar planes at the solution (the epipolar gates)"}}},
          {"units", "whitened: sigmas; raw: log range ratio (sre), px (coplanarity)"}};
}

nlohmann::json TripletsJson(const TripletBuild& tb, const bool (&use)[kNumConstellations],
                            const SreSolution& sol) {
  nlohmann::json j;
  for (int c = 0; c < kNumConstellations; ++c) {
    if (!use[c]) continue;
    j[ConstellationName(static_cast<Constellation>(c))] = {{"matched", tb.counts[c].matched},
                                                           {"verified", tb.counts[c].verified},
                                                           {"bucketed", tb.counts[c].bucketed},
                                                           {"used", sol.used[c]},
                                                           {"inliers", sol.inliers[c]}};
  }
  j["coplanarity"] = {{"used", sol.coplanarity_used}, {"inliers", sol.coplanarity_inliers}};
  return j;
}

std::vector<ObservedDirection> ObservedDirections(const std::vector<WeakDirection>& weakest) {
  std::vector<ObservedDirection> out;
  for (const WeakDirection& w : weakest) {
    std::ostringstream words;
    words << w.words << ": data-only 1-sigma along it = " << std::setprecision(3)
          << w.data_sigma_in_prior_sigmas << " prior sigmas"
          << (w.data_sigma_in_prior_sigmas > 1 ? " (not seen by the data; the prior decides)" : "");
    out.push_back({w.words, words.str(), w.data_sigma_in_prior_sigmas, w.components});
  }
  return out;
}

Observability SreObservability(const SreSolution& sol) {
  Observability o;
  o.support = sol.support;
  o.weakest = ObservedDirections(sol.weakest);
  o.not_observable = {"baseline length (held at the initial calibration)"};
  o.structured_coplanarity_whitened = sol.information.structured_coplanarity;
  o.depth_split = sol.depth_split;
  o.note =
      "support: per free parameter (focal lengths as focal.scale, focal.ratio, left/right.aspect: "
      "logs): data-only sigma from 1/data^2 = 1/posterior^2 - 1/prior^2 (null: the data add "
      "nothing); systematic_sigma: the move a keypoint error of options.systematic_px common to "
      "all observations could cause (structured_coplanarity_whitened, the coplanarity residuals' "
      "smooth structure beyond the model in residual sigmas, is reported only), for "
      "the focal coordinates the larger of that and the depth split's (depth_split: the near "
      "and far halves' disagreement beyond their data sigmas); held_by_prior "
      "(held_reason) when hypot(data_sigma, systematic_sigma) exceeds the prior sigma: the value "
      "stays at the prior and its sigma is the prior's. "
      "weakest: eigenvectors of the data-only whitened J^T J in units of each parameter's prior "
      "sigma, weakest first";
  return o;
}

CalibrationInfo SreInfo(const SelfCalibrationOptions& opt, const SreSolveOptions& so,
                        const SreEpochs& epochs, const SreTriplets& t,
                        const bool (&use)[kNumConstellations], const RigState& state0,
                        const SreSolution& sol, const SreVerdict& verdict) {
  CalibrationInfo info = SelfcalInfoHeader("sre", kSreMethodDetail, state0.lens, opt);
  info.options = SreOptionsJson(opt, so, epochs, t);
  info.state = SreCalibrationState(state0, sol);
  info.observability = ToJson(SreObservability(sol));
  SetVerdict(verdict.acceptance, &info);
  info.extra["relative_deg"] = RelativeDegJson(sol.state);
  info.extra["residuals"] = SreResidualsJson(sol);
  info.extra["triplets"] = TripletsJson(t.build, use, sol);
  info.extra["features_total"] = t.build.features_total;
  info.extra["solver"] = {{"iterations", sol.iterations}, {"termination", sol.termination}};
  info.timings_s = {{"features", t.build.features_seconds},
                    {"matching", t.build.matching_seconds},
                    {"solve", sol.seconds},
                    {"held_out_matching", verdict.held_out_seconds},
                    {"independent_checks", verdict.checks_seconds}};
  return info;
}

// --- phase 8: the CALDIR ------------------------------------------------------------------------

// epochs.csv: estimate k is after the k-th solve epoch (SreEpochs::solve), stereo pair
// split.solve[k] of the session.
std::string SreEpochsCsv(const std::vector<EpochEstimate>& estimates, const SreEpochs& epochs,
                         const std::vector<StereoPairFiles>& pairs, LensModel lens) {
  std::vector<std::string> names;
  for (const ParamRef& p : AllParams(lens)) names.push_back(p.name);
  std::vector<EpochRow> rows;
  for (const EpochEstimate& e : estimates) {
    EpochRow r;
    r.epoch = e.epoch;
    r.pair = epochs.split.solve[e.epoch];
    r.t_ns = pairs[r.pair].t_ns;
    r.observations = e.num_triplets;
    for (const ParamRef& p : AllParams(lens)) r.values.push_back(GetParam(e.state, p));
    rows.push_back(r);
  }
  return EpochsCsv(names, {}, rows);
}

void ReportHeldByPrior(const SreSolution& sol) {
  Observability o;
  o.support = sol.support;
  const std::vector<std::string> held = o.HeldByPrior();
  if (held.empty()) return;
  std::cerr << "selfcal: held at the prior (the data cannot support them):";
  for (const std::string& h : held) std::cerr << " " << h;
  std::cerr << "\n";
}

}  // namespace

std::vector<ParameterMove> AcceptanceMoves(const SreSolution& sol, const RigState& initial) {
  std::vector<ParameterMove> moves;
  const Eigen::Vector4d focal_move = FocalCoords(sol.state, initial);
  for (const CoordinateSupport& c : sol.support) {
    // A held coordinate sits at its prior mean, the initial value: the solve did not move it (its
    // focal coordinates differ from 0 by the logs' round-off only, which a zero sigma would judge).
    if (c.held_by_prior) continue;
    ParameterMove m;
    m.name = c.name;
    const auto p = FindParam(initial.lens, c.name);
    for (int h = 0; h < kNumFocalCoords; ++h)
      if (c.name == kFocalCoordNames[h]) m.move = focal_move[h];
    if (p) m.move = GetParam(sol.state, *p) - GetParam(initial, *p);
    m.sigma = DataSupportedMoveSigma(c.prior_sigma, WithSystematic(c));
    moves.push_back(m);
  }
  if (sol.support.empty()) {  // no prior: no move limit
    for (const std::string& n : sol.free_params) {
      const ParamRef p = *FindParam(initial.lens, n);
      moves.push_back({n, GetParam(sol.state, p) - GetParam(initial, p),
                       std::numeric_limits<double>::infinity()});
    }
  }
  return moves;
}

SelfCalibrationResult RunSelfCalibration(const SelfCalibrationOptions& requested) {
  const SelfCalibrationOptions& opt = requested;
  const Stopwatch total;
  CheckOutputFree(opt.out, opt.force);
  bool use[kNumConstellations];
  ParseConstellations(opt.constellations, &use);
  const SreInputs in = LoadSreInputs(opt);
  const SreEpochs epochs = MakeEpochs(opt, in);
  const RigState state0 = RigState::FromRig(in.run.init.rig);
  const SreSolveOptions so = MakeSolveOptions(opt, in, state0);
  SreTriplets triplets = BuildSreData(opt, in.run, epochs, use);
  SreSolve solved = Solve(opt, triplets.build.data, state0, so);
  SreVerdict verdict = Accept(opt, epochs, in.run.init.rig, state0, solved);
  verdict.acceptance.held_out_pairs = static_cast<int>(epochs.split.held_out.size());
  verdict.acceptance.Recommend(opt.init);

  SelfCalibrationResult res;
  res.info = SreInfo(opt, so, epochs, triplets, use, state0, solved.solution, verdict);
  res.info.timings_s["total"] = total.Seconds();
  // Unsolved: the CALDIR holds the initial calibration itself, not a round trip through the state.
  const std::string epochs_csv =
      opt.mode == RunMode::kIncremental
          ? SreEpochsCsv(solved.estimates, epochs, in.run.pairs, state0.lens)
          : std::string();
  WriteSelfcalCalDir(opt,
                     solved.insufficient.empty() ? solved.solution.state.ToRig() : in.run.init.rig,
                     res.info, epochs_csv);
  ReportVerdict(verdict.acceptance, opt.init);
  ReportHeldByPrior(solved.solution);
  res.solution = std::move(solved.solution);
  return res;
}

}  // namespace stereocal::selfcal
