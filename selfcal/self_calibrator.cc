#include "selfcal/self_calibrator.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <utility>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/navigation.h"
#include "core/session.h"
#include "core/version.h"

namespace stereocal::selfcal {

namespace fs = std::filesystem;

void SelfCalibrationOptions::Check() const {
  if (session.empty()) throw InputError("selfcal: --session is required");
  if (init.empty()) throw InputError("selfcal: --init is required");
  if (out.empty()) throw InputError("selfcal: --out is required");
  if (mode != "batch" && mode != "incremental")
    throw InputError("--mode: '" + mode + "' is not batch or incremental");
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
  if (focal_prior != "structured" && focal_prior != "independent")
    throw InputError("--focal-prior: '" + focal_prior + "' is not structured or independent");
  if (!(inject_outliers >= 0 && inject_outliers < 1))
    throw InputError("--inject-outliers: fraction must be in [0, 1)");
  matching.Check();
}

PriorSpec PriorFromCalibrationInfo(const nlohmann::json& info, const SreState& mean,
                                   const std::vector<std::string>& free_params,
                                   bool structured_focal) {
  PriorSpec p;
  p.enabled = true;
  p.mean = mean;
  std::map<std::string, double> ref_sigma;
  if (info.is_object() && info.contains("state") && info["state"].is_object()) {
    const nlohmann::json& st = info["state"];
    if (st.contains("names") && st.contains("sigma") && st["names"].is_array() &&
        st["sigma"].is_array() && st["names"].size() == st["sigma"].size()) {
      for (size_t i = 0; i < st["names"].size(); ++i) {
        if (!st["names"][i].is_string() || !st["sigma"][i].is_number()) continue;
        std::string name = st["names"][i].get<std::string>();
        // Reference rt of right_from_left: for small angles its rotation vector is minus the
        // (pitch, yaw, roll) of left_from_right about (x, y, z); the translation's y, z are ~ ty,
        // tz.
        if (name == "right_from_left.rx")
          name = "pitch";
        else if (name == "right_from_left.ry")
          name = "yaw";
        else if (name == "right_from_left.rz")
          name = "roll";
        else if (name == "right_from_left.ty")
          name = "ty";
        else if (name == "right_from_left.tz")
          name = "tz";
        ref_sigma[name] = st["sigma"][i].get<double>();
      }
    }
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

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

nlohmann::json StatsJson(const ResidualStats& s) {
  return {{"count", s.count},
          {"rms_whitened", s.rms_whitened},
          {"median_abs_whitened", s.median_abs_whitened},
          {"rms_raw", s.rms_raw},
          {"median_abs_raw", s.median_abs_raw}};
}

void SaveFailed(const std::string& out, const SreState& last, const std::string& message) {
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

// Replaces a fraction of the triplets and stereo matches by gross outliers (one observation at a
// uniform random pixel); returns how many of each were replaced.
std::pair<int, int> InjectOutliers(SreData* data, double fraction, unsigned seed, int width,
                                   int height) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  auto random_pixel = [&] {
    return Eigen::Vector2d(uni(rng) * (width - 1), uni(rng) * (height - 1));
  };
  int nt = 0, ns = 0;
  for (Triplet& t : data->triplets) {
    if (uni(rng) >= fraction) continue;
    t.obs[std::min(2, static_cast<int>(uni(rng) * 3))].q = random_pixel();
    ++nt;
  }
  for (StereoMatch& m : data->stereo_matches) {
    if (uni(rng) >= fraction) continue;
    (uni(rng) < 0.5 ? m.ql : m.qr) = random_pixel();
    ++ns;
  }
  return {nt, ns};
}

std::vector<bool> ParseConstellations(const std::string& spec, bool (*out)[kNumConstellations]) {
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
  return {(*out)[0], (*out)[1]};
}

// The do-no-harm test (acceptance.h) on the held-out frames: their stereo matches under the
// initial and the new calibration, and every supported coordinate's move against the 1-sigma
// the data support (focal lengths in the focal coordinates when their prior is structured).
AcceptanceResult Accept(const SelfCalibrationOptions& opt, const std::vector<StereoEpoch>& held,
                        const std::vector<int>& frames, const StereoRig& initial,
                        const SreState& state0, const SreSolution& sol, double* seconds) {
  if (!opt.acceptance) {
    AcceptanceResult a;
    a.reasons.push_back("acceptance test switched off (--no-acceptance)");
    return a;
  }
  const std::vector<HeldOutMatch> matches =
      MatchHeldOut(held, frames, initial, opt.matching, seconds);
  return TestAcceptance(matches, initial, sol.state.ToRig(), AcceptanceMoves(sol, state0));
}

}  // namespace

std::vector<ParameterMove> AcceptanceMoves(const SreSolution& sol, const SreState& initial) {
  std::vector<ParameterMove> moves;
  const Eigen::Vector4d focal_move = FocalCoords(sol.state, initial);
  for (const CoordinateSupport& c : sol.support) {
    ParameterMove m;
    m.name = c.name;
    const auto p = FindParam(initial.lens, c.name);
    for (int h = 0; h < kNumFocalCoords; ++h)
      if (c.name == kFocalCoordNames[h]) m.move = focal_move[h];
    if (p) m.move = GetParam(sol.state, *p) - GetParam(initial, *p);
    m.sigma = DataSupportedMoveSigma(c.prior_sigma, c.posterior_sigma);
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

SelfCalibrationResult RunSelfCalibration(const SelfCalibrationOptions& opt_in) {
  SelfCalibrationOptions opt = opt_in;
  opt.Check();
  const auto t_total = Clock::now();
  if (fs::exists(opt.out) && !fs::is_empty(opt.out) && !opt.force)
    throw FileError(opt.out, "exists and is not empty (use --force to overwrite)");
  bool use[kNumConstellations];
  ParseConstellations(opt.constellations, &use);

  // Inputs through core.
  const Session session = Session::Open(opt.session, opt.pair_tolerance_ms);
  const Calibration init = ReadCalDir(opt.init);
  if (!init.has_right)
    throw FileError(opt.init, "is a single-camera calibration; selfcal needs a stereo rig");
  const SessionInfo& si = session.info();
  if (!init.rig.left.SameSize(init.rig.right))
    throw FileError(opt.init, "left and right cameras have different image sizes");
  if (si.width > 0 && (si.width != init.rig.left.width || si.height != init.rig.left.height)) {
    std::ostringstream s;
    s << "calibration is for " << init.rig.left.width << "x" << init.rig.left.height
      << " images but session " << opt.session << " has " << si.width << "x" << si.height;
    throw FileError(opt.init, s.str());
  }
  if (!session.HasNav())
    throw FileError(opt.session, "has no navigation (nav0/data.csv); selfcal needs own-ship nav");
  if (!si.body_from_cam0)
    throw FileError(opt.session + "/session.yaml",
                    "body_from_cam0 (camera mounting) is missing; selfcal needs it");
  const NavTrack nav = session.LoadNav();
  std::vector<StereoPairFiles> pairs = session.Pairs();
  if (opt.frames > 0 && static_cast<int>(pairs.size()) > opt.frames) pairs.resize(opt.frames);
  if (pairs.size() < 2) {
    throw FileError(opt.session, "needs at least 2 stereo pairs, found " +
                                     std::to_string(pairs.size()) + " with pairing tolerance " +
                                     session.PairToleranceText() +
                                     " (a larger --pair-tolerance-ms may pair more frames)");
  }
  for (const StereoPairFiles& p : pairs) {
    if (!nav.Covers(p.t_ns)) {
      std::ostringstream s;
      s << "navigation covers [" << nav.begin_ns() << ", " << nav.end_ns() << "] ns but image "
        << p.left_path << " is at " << p.t_ns << " ns";
      throw FileError(opt.session + "/nav0/data.csv", s.str());
    }
  }
  // Frames held back from the solve for the acceptance test (every 5th pair; acceptance.h).
  FrameSplit split;
  if (opt.acceptance) {
    split = SplitFrames(static_cast<int>(pairs.size()));
  } else {
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) split.solve.push_back(i);
  }
  std::vector<StereoEpoch> epochs, held_epochs;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Rigid3 nav_from_left = nav.NavFromBody(pairs[i].t_ns) * *si.body_from_cam0;
    if (i == 0) origin = nav_from_left.translation;
    StereoEpoch e;
    e.left_path = pairs[i].left_path;
    e.right_path = pairs[i].right_path;
    e.pose.nav_from_left_rot = nav_from_left.RotationMatrix();
    e.pose.left_in_nav = nav_from_left.translation - origin;  // small numbers
    (opt.acceptance && IsHeldOut(static_cast<int>(i)) ? held_epochs : epochs).push_back(e);
  }
  if (epochs.size() < 2) throw FileError(opt.session, "needs at least 2 stereo pairs to solve on");
  // Temporal gap: fixed or the smallest with a median motion >= min_motion_m (docs/selfcal.md:
  // the per-epoch nav error is a large fraction of a 1.5 m step).
  int gap = 1;
  if (opt.temporal_gap == "auto") {
    const int n = static_cast<int>(epochs.size());
    for (gap = 1; gap < std::min(opt.max_auto_gap, n - 1); ++gap) {
      std::vector<double> d;
      for (int k = gap; k < n; ++k)
        d.push_back((epochs[k].pose.left_in_nav - epochs[k - gap].pose.left_in_nav).norm());
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      if (d[d.size() / 2] >= opt.min_motion_m) break;
    }
  } else {
    gap = std::stoi(opt.temporal_gap);
  }

  SreState state0 = SreState::FromRig(init.rig);
  SreSolveOptions so = opt.solve;
  so.free_params = ParseFreeParams(state0.lens, opt.free);
  so.robust = RobustLoss::Parse(opt.robust);
  so.whiten = opt.whiten;
  so.num_threads = opt.matching.num_threads;
  so.verbose = opt.verbose;
  so.nav_error = NavErrorModel::FromNav(nav);
  if (opt.prior == "none") {
    so.prior.enabled = false;
  } else {
    const std::string prior_dir = opt.prior.empty() ? opt.init : opt.prior;
    const Calibration pc = prior_dir == opt.init ? init : ReadCalDir(prior_dir);
    if (!pc.has_right || pc.rig.left.lens != init.rig.left.lens ||
        !pc.rig.left.SameSize(init.rig.left))
      throw FileError(
          prior_dir, "prior calibration does not match the initial one (lens model, size, stereo)");
    so.prior = PriorFromCalibrationInfo(pc.info, SreState::FromRig(pc.rig), so.free_params,
                                        opt.focal_prior == "structured");
  }

  // Triplets.
  if (opt.verbose)
    std::cerr << "selfcal: " << epochs.size() << " stereo pairs, temporal gap " << gap << "\n";
  TripletBuild tb = BuildTriplets(epochs, init.rig, gap, use, opt.matching);
  for (int i : split.solve)
    tb.data.epoch_time_s.push_back(1e-9 * static_cast<double>(pairs[i].t_ns - pairs[0].t_ns));
  for (int c = 0; c < kNumConstellations; ++c) {
    if (use[c] && tb.counts[c].bucketed < 10) {
      std::ostringstream s;
      s << "selfcal: too few triplets in constellation "
        << ConstellationName(static_cast<Constellation>(c)) << " (" << tb.counts[c].matched
        << " matched, " << tb.counts[c].verified << " verified, " << tb.counts[c].bucketed
        << " after bucketing; need >= 10)";
      throw RuntimeFailure(s.str());
    }
  }
  if (opt.verbose) {
    for (int c = 0; c < kNumConstellations; ++c)
      std::cerr << "selfcal: " << ConstellationName(static_cast<Constellation>(c)) << ": "
                << tb.counts[c].matched << " matched, " << tb.counts[c].verified << " verified, "
                << tb.counts[c].bucketed << " bucketed\n";
    std::cerr << "selfcal: features " << tb.features_seconds << " s, matching "
              << tb.matching_seconds << " s\n";
  }

  std::pair<int, int> injected{0, 0};
  if (opt.inject_outliers > 0) {
    injected = InjectOutliers(&tb.data, opt.inject_outliers, opt.inject_seed, init.rig.left.width,
                              init.rig.left.height);
    if (opt.verbose)
      std::cerr << "selfcal: injected outliers into " << injected.first << " triplets and "
                << injected.second << " stereo matches\n";
  }

  // Solve.
  SelfCalibrationResult res;
  nlohmann::json per_epoch = nlohmann::json::array();
  std::vector<EpochEstimate> estimates;
  try {
    if (opt.mode == "batch") {
      res.solution = SolveSre(tb.data, state0, so);
    } else {
      res.solution = SolveSreIncremental(tb.data, state0, so,
                                         [&](const EpochEstimate& e) { estimates.push_back(e); });
    }
  } catch (const SolveFailure& f) {
    SaveFailed(opt.out, f.last_state, f.what());
    throw RuntimeFailure(std::string(f.what()) + " (last state in " + opt.out +
                         ".failed/last_state.json)");
  }
  const SreSolution& sol = res.solution;
  double held_out_seconds = 0;
  const AcceptanceResult acceptance =
      Accept(opt, held_epochs, split.held_out, init.rig, state0, sol, &held_out_seconds);

  // calibration.json
  nlohmann::json j;
  j["format"] = "stereocal-calibration/1";
  j["method"] = "sre";
  j["method_detail"] =
      "SRE self-calibration: scale restraint (log range ratio) per triplet + coplanarity per "
      "stereo match, "
      "first-order whitening, Ceres LM with robust loss on data, quadratic priors";
  j["software_version"] = SoftwareVersion();
  j["software_git"] = SoftwareGit();
  j["lens_model"] = LensModelName(state0.lens);
  j["inputs"] = {{"session", opt.session},
                 {"init", opt.init},
                 {"prior", opt.prior.empty() ? opt.init : opt.prior}};
  j["options"] = {{"mode", opt.mode},
                  {"features", opt.matching.features},
                  {"constellations", opt.constellations},
                  {"free", opt.free},
                  {"robust", so.robust.ToString()},
                  {"ransac", opt.matching.ransac},
                  {"whiten", opt.whiten},
                  {"temporal_gap", gap},
                  {"frames", static_cast<int>(epochs.size())},
                  {"pixel_sigma_px", so.pixel_sigma},
                  {"motion_sigma_m", so.motion_sigma},
                  {"nav_prior", so.nav_prior},
                  {"focal_prior", opt.focal_prior},
                  {"hold_unsupported", so.hold_unsupported},
                  {"nav_error_model",
                   so.nav_prior == "gauss-markov" ? so.nav_error.ToString() : std::string("white")},
                  {"bucket_px", opt.matching.bucket_px},
                  {"per_cell", opt.matching.per_cell}};
  if (opt.inject_outliers > 0)
    j["options"]["injected_outliers"] = {{"fraction", opt.inject_outliers},
                                         {"seed", opt.inject_seed},
                                         {"triplets", injected.first},
                                         {"stereo_matches", injected.second}};
  nlohmann::json state;
  std::vector<std::string> names;
  std::vector<double> values, sigma;
  for (const ParamRef& p : AllParams(state0.lens)) {
    names.push_back(p.name);
    values.push_back(GetParam(sol.state, p));
    auto it = sol.sigma.find(p.name);
    sigma.push_back(it != sol.sigma.end() ? it->second : 0.0);
  }
  state["names"] = names;
  state["values"] = values;
  state["sigma"] = sigma;
  state["free"] = sol.free_params;
  std::vector<std::vector<double>> cov;
  for (int r = 0; r < sol.covariance.rows(); ++r) {
    cov.emplace_back();
    for (int c = 0; c < sol.covariance.cols(); ++c) cov.back().push_back(sol.covariance(r, c));
  }
  state["covariance"] = cov;
  state["covariance_names"] = sol.free_params;
  state["covariance_note"] =
      "ceres::Covariance of the final whitened problem (free parameters, covariance_names order), "
      "scaled by "
      "max(1, a posteriori variance factor); roll pitch yaw in radians: left_from_right = Ry(yaw) "
      "Rx(pitch) "
      "Rz(roll); ty tz: right camera centre in the left frame, metres; baseline length held fixed; "
      "fixed "
      "parameters have sigma 0";
  state["variance_factor"] = sol.variance_factor;
  state["baseline_m"] = state0.baseline_length;
  j["state"] = state;
  j["relative_deg"] = {{"roll", sol.state.rotation[kRoll] * kRadToDeg},
                       {"pitch", sol.state.rotation[kPitch] * kRadToDeg},
                       {"yaw", sol.state.rotation[kYaw] * kRadToDeg}};
  j["residuals"] = {{"sre_before", StatsJson(sol.sre_before)},
                    {"sre_after", StatsJson(sol.sre_after)},
                    {"coplanarity_before", StatsJson(sol.coplanarity_before)},
                    {"coplanarity_after", StatsJson(sol.coplanarity_after)},
                    {"epipolar_px",
                     {{"stereo_median", sol.epipolar_stereo_px[0]},
                      {"stereo_p99", sol.epipolar_stereo_px[1]},
                      {"temporal_median", sol.epipolar_temporal_px[0]},
                      {"temporal_p99", sol.epipolar_temporal_px[1]},
                      {"note", "distance of the used triplets' stereo / temporal pairs from their "
                               "epipolar planes at the solution (the epipolar gates)"}}},
                    {"units", "whitened: sigmas; raw: log range ratio (sre), px (coplanarity)"}};
  nlohmann::json trip;
  for (int c = 0; c < kNumConstellations; ++c) {
    if (!use[c]) continue;
    trip[ConstellationName(static_cast<Constellation>(c))] = {{"matched", tb.counts[c].matched},
                                                              {"verified", tb.counts[c].verified},
                                                              {"bucketed", tb.counts[c].bucketed},
                                                              {"used", sol.used[c]},
                                                              {"inliers", sol.inliers[c]}};
  }
  trip["coplanarity"] = {{"used", sol.coplanarity_used}, {"inliers", sol.coplanarity_inliers}};
  j["triplets"] = trip;
  j["features_total"] = tb.features_total;
  nlohmann::json weak = nlohmann::json::array();
  for (const WeakDirection& w : sol.weakest) {
    nlohmann::json comp = nlohmann::json::object();
    for (const auto& [n, v] : w.components) comp[n] = v;
    std::ostringstream words;
    words << w.words << ": data-only 1-sigma along it = " << std::setprecision(3)
          << w.data_sigma_in_prior_sigmas << " prior sigmas"
          << (w.data_sigma_in_prior_sigmas > 1 ? " (not seen by the data; the prior decides)" : "");
    weak.push_back({{"direction", w.words},
                    {"summary", words.str()},
                    {"data_sigma_in_prior_sigmas", w.data_sigma_in_prior_sigmas},
                    {"components", comp}});
  }
  nlohmann::json support = nlohmann::json::array();
  std::vector<std::string> held;
  for (const CoordinateSupport& c : sol.support) {
    support.push_back({{"name", c.name},
                       {"prior_sigma", c.prior_sigma},
                       {"posterior_sigma", c.posterior_sigma},
                       {"data_sigma", std::isfinite(c.data_sigma) ? nlohmann::json(c.data_sigma)
                                                                  : nlohmann::json(nullptr)},
                       {"held_by_prior", c.held_by_prior}});
    if (c.held_by_prior) held.push_back(c.name);
  }
  j["observability"] = {
      {"support", support},
      {"held_by_prior", held},
      {"support_note",
       "per free parameter (focal lengths as focal.common, focal.ratio, left/right.aspect: logs): "
       "data-only sigma from 1/data^2 = 1/posterior^2 - 1/prior^2 (null: the data add nothing); "
       "held_by_prior when it exceeds the prior sigma: the value stays at the prior and its sigma "
       "is the prior's"},
      {"weakest", weak},
      {"note",
       "eigenvectors of the data-only whitened J^T J in units of each parameter's prior "
       "sigma, weakest first"}};
  j["accepted"] = acceptance.accepted;
  j["acceptance"] = acceptance.ToJson();
  j["acceptance"]["held_out_pairs"] = split.held_out.size();
  j["acceptance"]["recommendation"] =
      acceptance.accepted ? "this calibration" : "the initial calibration (" + opt.init + ")";
  j["solver"] = {{"iterations", sol.iterations}, {"termination", sol.termination}};
  j["timings_s"] = {{"features", tb.features_seconds},
                    {"matching", tb.matching_seconds},
                    {"solve", sol.seconds},
                    {"held_out_matching", held_out_seconds},
                    {"total", Since(t_total)}};

  Calibration out;
  out.rig = sol.state.ToRig();
  out.has_right = true;
  out.info = j;
  WriteCalDir(opt.out, out, opt.force);
  if (opt.mode == "incremental") {
    std::ofstream f(opt.out + "/epochs.csv");
    f << "#epoch,num_triplets";
    for (const ParamRef& p : AllParams(state0.lens)) f << "," << p.name;
    f << "\n" << std::setprecision(12);
    for (const EpochEstimate& e : estimates) {
      f << e.epoch << "," << e.num_triplets;
      for (const ParamRef& p : AllParams(state0.lens)) f << "," << GetParam(e.state, p);
      f << "\n";
    }
    if (!f) throw FileError(opt.out + "/epochs.csv", "cannot write");
  }
  if (acceptance.accepted) {
    std::cerr << "selfcal: accepted (held-out coplanarity median " << acceptance.initial_median_px
              << " -> " << acceptance.new_median_px << " px over " << acceptance.matches
              << " matches, z " << acceptance.z << ")\n";
  } else {
    std::cerr << "selfcal: NOT accepted; the initial calibration " << opt.init
              << " stays the recommendation:";
    for (const std::string& r : acceptance.reasons) std::cerr << "\n  - " << r;
    std::cerr << "\n";
  }
  if (!held.empty()) {
    std::cerr << "selfcal: held at the prior (the data cannot support them):";
    for (const std::string& h : held) std::cerr << " " << h;
    std::cerr << "\n";
  }
  res.info = j;
  return res;
}

}  // namespace stereocal::selfcal
