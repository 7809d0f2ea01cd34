// stereocal selfcal --method epipolar: session + initial CALDIR -> CALDIR (epipolar_calibrator.h).
#include "selfcal/epipolar_calibrator.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/session.h"
#include "core/version.h"

namespace stereocal::selfcal {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Prior of the epipolar state from a CALDIR's calibration.json (PriorFromCalibrationInfo: the
// reference's own 1-sigma in quadrature with the documented drift). The focal ratio's relative
// sigma is both focal lengths' relative sigmas in quadrature.
void SetPrior(const Calibration& pc, EpipolarSolveOptions* so) {
  const SreState mean = SreState::FromRig(pc.rig);
  const PriorSpec p = PriorFromCalibrationInfo(
      pc.info, mean, {"roll", "pitch", "yaw", "left.fy", "right.fy", "right.cx", "right.cy"});
  so->prior_mean = EpipolarStateFromRig(pc.rig);
  for (const char* n : {"roll", "pitch", "yaw", "right.cx", "right.cy"})
    so->prior_sigma[n] = p.sigma.at(n);
  so->prior_sigma["right.focal_ratio"] =
      so->prior_mean[kEpiFocalRatio] *
      std::hypot(p.sigma.at("left.fy") / mean.left[1], p.sigma.at("right.fy") / mean.right[1]);
}

// Robustness test: one side of this fraction of the matches becomes a uniform random pixel.
int InjectMatchOutliers(std::vector<StereoMatch>* m, double fraction, unsigned seed, int w, int h) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  int n = 0;
  for (StereoMatch& s : *m) {
    if (uni(rng) >= fraction) continue;
    (uni(rng) < 0.5 ? s.ql : s.qr) = Eigen::Vector2d(uni(rng) * (w - 1), uni(rng) * (h - 1));
    ++n;
  }
  return n;
}

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// Writes `text` to `path` through a temporary sibling and a rename.
void WriteFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << text;
    if (!f.flush()) throw FileError(tmp, "cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw FileError(path, "cannot rename " + tmp + ": " + ec.message());
}

std::string EpochsCsv(const std::vector<EpipolarEpoch>& epochs,
                      const std::vector<StereoPairFiles>& pairs,
                      const std::vector<std::string>& free) {
  std::ostringstream f;
  f << "#epoch,t_ns,num_matches";
  for (const std::string& n : EpipolarParamNames()) f << "," << n;
  for (const std::string& n : free) f << ",sigma." << n;
  f << "\n" << std::setprecision(12);
  for (const EpipolarEpoch& e : epochs) {
    f << e.epoch << "," << pairs[e.epoch].t_ns << "," << e.matches;
    for (double v : e.x) f << "," << v;
    for (const std::string& n : free) f << "," << e.sigma.at(n);
    f << "\n";
  }
  return f.str();
}

// calibration.json 'state' in selfcal's parameter names (so eval, the report and the bench read
// it as they read SRE's), with right.focal_ratio added; fixed parameters have sigma 0.
nlohmann::json StateJson(const StereoRig& rig, const EpipolarSolution& sol) {
  const SreState s = SreState::FromRig(rig);
  std::vector<std::string> names;
  std::vector<double> values, sigma;
  const double sr = sol.sigma.count("right.focal_ratio") ? sol.sigma.at("right.focal_ratio") : 0;
  for (const ParamRef& p : AllParams(s.lens)) {
    names.push_back(p.name);
    values.push_back(GetParam(s, p));
    double sg = sol.sigma.count(p.name) ? sol.sigma.at(p.name) : 0.0;
    if (p.name == "right.fy") sg = sr * s.left[1];
    if (p.name == "right.fx") sg = sr * s.left[1] * s.right[0] / s.right[1];
    sigma.push_back(sg);
  }
  names.push_back("right.focal_ratio");
  values.push_back(sol.x[kEpiFocalRatio]);
  sigma.push_back(sr);
  std::vector<std::vector<double>> cov;
  for (int r = 0; r < sol.covariance.rows(); ++r) {
    cov.emplace_back();
    for (int c = 0; c < sol.covariance.cols(); ++c) cov.back().push_back(sol.covariance(r, c));
  }
  return {{"names", names},
          {"values", values},
          {"sigma", sigma},
          {"free", sol.free_params},
          {"covariance", cov},
          {"covariance_names", sol.free_params},
          {"covariance_note",
           "(data information + prior information)^-1 of the free parameters, scaled by max(1, "
           "a posteriori variance factor); roll pitch yaw in radians (left_from_right = Ry(yaw) "
           "Rx(pitch) Rz(roll)); right.focal_ratio = right.fy / left.fy (right.fx keeps its "
           "fx/fy); everything else is held at the initial calibration (sigma 0)"},
          {"variance_factor", sol.variance_factor},
          {"baseline_m", s.baseline_length}};
}

nlohmann::json ObservabilityJson(const EpipolarSolution& sol) {
  nlohmann::json per = nlohmann::json::array();
  for (const EpipolarParamReport& r : sol.observability)
    per.push_back({{"name", r.name},
                   {"prior_sigma", Num(r.prior_sigma)},
                   {"data_sigma", Num(r.data_sigma)},
                   {"posterior_sigma", Num(r.posterior_sigma)},
                   {"held_by_prior", r.held_by_prior}});
  return {{"parameters", per},
          {"weakest", sol.weakest_direction},
          {"not_observable",
           {"common focal scale (left and right focal lengths together)", "baseline length",
            "baseline direction against the rotation (held at the initial calibration)"}},
          {"note",
           "coplanarity of stereo matches sees the relative rotation, the right/left focal ratio "
           "and the right principal point (the latter nearly degenerate with yaw and pitch); "
           "data_sigma: from the data alone; held_by_prior: data_sigma > prior_sigma"}};
}

}  // namespace

EpipolarCalibrationResult RunEpipolarCalibration(const SelfCalibrationOptions& opt,
                                                 const EpipolarRunOptions& run) {
  opt.Check();
  if (run.max_pairs < 0 || run.max_pairs == 1) throw InputError("--max-pairs: must be 0 or >= 2");
  const auto t_total = Clock::now();
  if (fs::exists(opt.out) && !fs::is_empty(opt.out) && !opt.force)
    throw FileError(opt.out, "exists and is not empty (use --force to overwrite)");
  EpipolarSolveOptions so;
  so.free_params = ParseEpipolarFree(opt.free);
  so.robust = RobustLoss::Parse(opt.robust);
  so.pixel_sigma = opt.solve.pixel_sigma;
  so.num_threads = opt.matching.num_threads;

  // Inputs through core. No navigation and no camera mounting: stereo matches only.
  const Session session = Session::Open(opt.session, opt.pair_tolerance_ms);
  const Calibration init = ReadCalDir(opt.init);
  if (!init.has_right)
    throw FileError(opt.init, "is a single-camera calibration; selfcal needs a stereo rig");
  const SessionInfo& si = session.info();
  if (!init.rig.left.SameSize(init.rig.right) ||
      (si.width > 0 && (si.width != init.rig.left.width || si.height != init.rig.left.height)))
    throw FileError(opt.init, "image size of the calibration (" +
                                  std::to_string(init.rig.left.width) + "x" +
                                  std::to_string(init.rig.left.height) +
                                  ") does not match both cameras and session " + opt.session);
  if (opt.prior == "none") {
    so.prior_enabled = false;
  } else {
    const std::string prior_dir = opt.prior.empty() ? opt.init : opt.prior;
    const Calibration pc = prior_dir == opt.init ? init : ReadCalDir(prior_dir);
    if (!pc.has_right || pc.rig.left.lens != init.rig.left.lens ||
        !pc.rig.left.SameSize(init.rig.left))
      throw FileError(
          prior_dir, "prior calibration does not match the initial one (lens model, size, stereo)");
    SetPrior(pc, &so);
  }
  so.Check();
  std::vector<StereoPairFiles> pairs = session.Pairs();
  if (opt.frames > 0 && static_cast<int>(pairs.size()) > opt.frames) pairs.resize(opt.frames);
  if (pairs.size() < 2) {
    throw FileError(opt.session, "needs at least 2 stereo pairs, found " +
                                     std::to_string(pairs.size()) + " with pairing tolerance " +
                                     session.PairToleranceText());
  }
  const size_t all_pairs = pairs.size();
  if (opt.mode == "batch" && run.max_pairs > 0 && static_cast<int>(pairs.size()) > run.max_pairs) {
    std::vector<StereoPairFiles> even;
    for (int i = 0; i < run.max_pairs; ++i)
      even.push_back(pairs[static_cast<size_t>(
          std::llround(static_cast<double>(i) * (pairs.size() - 1) / (run.max_pairs - 1)))]);
    pairs.swap(even);
  }
  std::vector<StereoEpoch> epochs(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    epochs[i].left_path = pairs[i].left_path;
    epochs[i].right_path = pairs[i].right_path;
  }

  StereoMatchBuild mb = BuildStereoMatches(epochs, init.rig, opt.matching);
  int injected = 0;
  if (opt.inject_outliers > 0)
    injected = InjectMatchOutliers(&mb.matches, opt.inject_outliers, opt.inject_seed,
                                   init.rig.left.width, init.rig.left.height);
  // Every 5th pair is held back for the acceptance test (acceptance.h).
  std::vector<StereoMatch> solve_matches;
  std::vector<HeldOutMatch> held_out;
  for (const StereoMatch& m : mb.matches) {
    if (IsHeldOut(m.epoch))
      held_out.push_back({m.epoch, m.ql, m.qr});
    else
      solve_matches.push_back(m);
  }
  if (opt.verbose)
    std::cerr << "selfcal epipolar: " << pairs.size() << " stereo pairs, " << solve_matches.size()
              << " matches to solve, " << held_out.size() << " held out; features "
              << mb.features_seconds << " s, matching " << mb.matching_seconds << " s\n";

  EpipolarCalibrationResult res;
  std::vector<EpipolarEpoch> estimates;
  if (opt.mode == "batch")
    res.solution = SolveEpipolar(solve_matches, init.rig, so);
  else
    res.solution = SolveEpipolarIncremental(
        solve_matches, init.rig, so, [&](const EpipolarEpoch& e) { estimates.push_back(e); });
  const EpipolarSolution& sol = res.solution;
  const StereoRig rig = RigFromEpipolarState(init.rig, sol.x);

  // Do-no-harm acceptance on the held-out pairs.
  const std::array<double, kEpipolarStateSize> x0 = EpipolarStateFromRig(init.rig);
  std::vector<ParameterMove> moves;
  const auto& names = EpipolarParamNames();
  for (const EpipolarParamReport& r : sol.observability) {
    const int k = static_cast<int>(std::find(names.begin(), names.end(), r.name) - names.begin());
    moves.push_back(
        {r.name, sol.x[k] - x0[k], DataSupportedMoveSigma(r.prior_sigma, r.posterior_sigma)});
  }
  res.acceptance = TestAcceptance(held_out, init.rig, rig, moves);

  nlohmann::json j;
  j["format"] = "stereocal-calibration/1";
  j["method"] = "epipolar";
  j["method_detail"] =
      "epipolar self-calibration: coplanarity of stereo matches (px), relative rotation and "
      "right/left focal ratio (optionally right principal point), the rest held at the initial "
      "calibration; Ceres LM with robust loss and quadratic priors; no navigation";
  j["software_version"] = SoftwareVersion();
  j["software_git"] = SoftwareGit();
  j["lens_model"] = LensModelName(init.rig.left.lens);
  j["inputs"] = {{"session", opt.session},
                 {"init", opt.init},
                 {"prior", opt.prior.empty() ? opt.init : opt.prior}};
  j["options"] = {{"mode", opt.mode},
                  {"features", opt.matching.features},
                  {"free", opt.free},
                  {"robust", so.robust.ToString()},
                  {"ransac", opt.matching.ransac},
                  {"frames", static_cast<int>(all_pairs)},
                  {"pairs_used", static_cast<int>(pairs.size())},
                  {"max_pairs", run.max_pairs},
                  {"pixel_sigma_px", so.pixel_sigma},
                  {"held_out_every", 5}};
  if (opt.inject_outliers > 0)
    j["options"]["injected_outliers"] = {
        {"fraction", opt.inject_outliers}, {"seed", opt.inject_seed}, {"stereo_matches", injected}};
  j["state"] = StateJson(rig, sol);
  const SreState s = SreState::FromRig(rig);
  j["relative_deg"] = {{"roll", s.rotation[kRoll] * kRadToDeg},
                       {"pitch", s.rotation[kPitch] * kRadToDeg},
                       {"yaw", s.rotation[kYaw] * kRadToDeg}};
  j["residuals"] = {{"coplanarity_before", {{"median_abs_raw", sol.median_abs_before_px}}},
                    {"coplanarity_after",
                     {{"count", sol.inliers},
                      {"median_abs_raw", sol.median_abs_after_px},
                      {"rms_raw", sol.rms_after_px}}},
                    {"units", "px (coplanarity, epipolar_cost.h), inliers"}};
  j["matches"] = {{"stereo", static_cast<int>(mb.matches.size())},
                  {"solve", static_cast<int>(solve_matches.size())},
                  {"held_out", static_cast<int>(held_out.size())},
                  {"used", sol.used},
                  {"inliers", sol.inliers}};
  j["features_total"] = mb.features_total;
  j["observability"] = ObservabilityJson(sol);
  j["solver"] = {{"iterations", sol.iterations}, {"termination", sol.termination}};
  j["accepted"] = res.acceptance.accepted;
  j["acceptance"] = res.acceptance.ToJson();
  j["recommendation"] =
      res.acceptance.accepted ? "this calibration" : "the initial calibration " + opt.init;
  j["timings_s"] = {{"features", mb.features_seconds},
                    {"matching", mb.matching_seconds},
                    {"solve", sol.seconds},
                    {"total", Since(t_total)}};

  Calibration out;
  out.rig = rig;
  out.has_right = true;
  out.info = j;
  WriteCalDir(opt.out, out, opt.force);
  if (opt.mode == "incremental")
    WriteFileAtomic(opt.out + "/epochs.csv", EpochsCsv(estimates, pairs, sol.free_params));
  if (!res.acceptance.accepted) {
    std::cerr << "selfcal: not accepted, keep the initial calibration " << opt.init << ":";
    for (const std::string& r : res.acceptance.reasons) std::cerr << "\n  " << r;
    std::cerr << "\n";
  }
  res.info = j;
  return res;
}

}  // namespace stereocal::selfcal
