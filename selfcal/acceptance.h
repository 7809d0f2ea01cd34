// Do-no-harm acceptance test of a self-calibration, independent of the method that produced it.
// Before a new calibration is published, it must explain stereo matches it never saw (frames held
// back from the solve) better than the initial calibration did, by a margin beyond the sampling
// noise, and no free parameter may have moved further than the data support. Otherwise the result
// is "not accepted" and the initial calibration stays the recommendation.
//
// Usage:
//   FrameSplit split = SplitFrames(num_pairs);          // every 5th stereo pair held out
//   ... solve on split.solve, match split.held_out (matched, RANSAC-verified) ...
//   Acceptance a = TestAcceptance(held_out_matches, initial_rig, new_rig, moves);
//   a.AddChecks(RunIndependentChecks(checks, initial_rig, new_rig));  // independent_check.h
//   a.Recommend(init_dir);  info["accepted"] = a.accepted;  info["acceptance"] = a.ToJson();
//
// The residual: for each held-out match, the angle of the right camera's ray off the epipolar
// plane spanned by the baseline and the left camera's ray, times the initial calibration's mean
// fy (pixels; to first order the vertical disparity after rectification). The same pixel scale is
// used for both calibrations, so a change of the residual is geometry only, never a rescaling.
//
// Rule 1, significant improvement. Per match the paired difference d_i = |r_i(initial)| -
// |r_i(new)| (each |r| capped at residual_cap_px, so a wrong match that survived RANSAC cannot
// decide alone). The mean of d must be positive with z = mean(d) / SE(mean(d)) >= min_z, where SE
// is the cluster-robust (sandwich) standard error with one cluster per frame: matches of one
// frame share that frame's timing and motion, so they are not independent, and an ordinary
// per-match standard error would make a frame-level effect look significant. min_z = 3.09 is a
// one-sided p of 0.001. Significance alone is not enough with thousands of matches (a
// 0.001 px improvement can be "significant"), so the median |r| must also drop by at least
// min_relative_drop (default 2 %) of the initial one. When the initial calibration is already
// as good, the new one (fitted to other frames' noise) does not improve held-out residuals, and
// the test keeps the initial calibration: the intended do-no-harm behaviour.
//
// Rule 2, no move beyond the data. Per free parameter, |new - initial| <= max_move_sigmas x
// sigma, where sigma is the 1-sigma of the move that the data support. For a Gaussian prior of
// sigma_prior and a posterior of sigma_post the estimate's move from the prior mean has, if the
// model holds, the standard deviation sqrt(sigma_prior^2 - sigma_post^2)
// (DataSupportedMoveSigma): a parameter the data see well may move by up to its prior drift, one
// the data do not see (sigma_post ~ sigma_prior) must not move; a move beyond that was pushed by
// something outside the model (an unmodelled error, a degenerate direction). max_move_sigmas = 4:
// two-sided p 6e-5 per parameter, so even with 25 free parameters a model that holds is rejected
// by this rule in under 0.2 % of runs.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "selfcal/independent_check.h"

namespace stereocal::selfcal {

// Which stereo pairs (by index 0..num_pairs-1) a solve may use and which are held out for the
// acceptance test: pair i is held out when i % every == every - 1 (so the first pairs are solve
// pairs and a session of fewer than `every` pairs holds none out). Deterministic; every >= 2.
// One pair in five: the held-out frames spread over the whole session, the solve keeps 80 %.
constexpr int kHeldOutEvery = 5;
struct FrameSplit {
  std::vector<int> solve, held_out;
};
FrameSplit SplitFrames(int num_pairs, int every = kHeldOutEvery);
bool IsHeldOut(int pair_index, int every = kHeldOutEvery);

// One matched, verified stereo match of a held-out frame.
struct HeldOutMatch {
  int frame = 0;  // stereo pair index (the cluster of the standard error)
  Eigen::Vector2d left = Eigen::Vector2d::Zero(), right = Eigen::Vector2d::Zero();  // pixels
};

// A free parameter's move and the 1-sigma of the move the data support (see above). sigma may
// be +infinity (no prior: anything the data say is allowed); it must not be negative or NaN.
struct ParameterMove {
  std::string name;  // "yaw", "right.fx", ... (as in --free)
  double move = 0;   // new - initial, in the parameter's unit
  double sigma = 0;
};

// Mean of d and its cluster-robust standard error (one cluster per frame), with the small-sample
// factor G / (G - 1):  SE^2 = G/(G-1) sum_g (sum_{i in g} (d_i - mean))^2 / N^2 (0 for one
// cluster). d must not be empty.
void ClusteredMean(const std::vector<double>& d, const std::vector<int>& cluster, double* mean,
                   double* se);
// v with `digits` decimals (the reasons' figures).
std::string Fixed(double v, int digits);

// sqrt(max(prior^2 - posterior^2, 0)); +infinity when prior is infinite or not positive (no
// prior).
double DataSupportedMoveSigma(double prior_sigma, double posterior_sigma);

struct AcceptanceOptions {
  double min_z = 3.09;              // one-sided p 0.001
  double min_relative_drop = 0.02;  // of the median |residual|
  double max_move_sigmas = 4.0;     // k
  double residual_cap_px = 10.0;    // |r| capped here (robustness to matches that are wrong)
  int min_matches = 50;             // fewer held-out matches: not accepted
  int min_frames = 2;               // fewer held-out frames: not accepted
  void Check() const;               // throws InputError
};

struct ParameterMoveCheck {
  std::string name;
  double move = 0, sigma = 0, ratio = 0;  // ratio = |move| / sigma (0 when move is 0)
  bool ok = true;
};

// The verdict of the do-no-harm test: the held-out rules above, the independent checks of depth
// scale and yaw (independent_check.h) and what the run recommends. `accepted` is true only when
// every rule holds and no check contradicts the change.
struct Acceptance {
  bool accepted = false;
  std::vector<std::string> reasons;  // why not accepted (empty when accepted)
  int matches = 0, frames = 0;       // held-out matches with a residual under both calibrations
  double initial_rms_px = 0, new_rms_px = 0;        // capped |r|
  double initial_median_px = 0, new_median_px = 0;  // |r|
  double relative_drop = 0;            // (initial_median - new_median) / initial_median
  double mean_drop_px = 0, se_px = 0;  // mean paired difference and its cluster-robust SE
  double z = 0;
  double required_relative_drop = 0, required_z = 0;  // the margins used
  double max_move_sigmas = 0;
  std::vector<ParameterMoveCheck> moves;
  int held_out_pairs = -1;  // stereo pairs held back from the solve (-1: not counted)
  std::vector<CheckResult> checks;
  // What no check decided ("depth_scale", "yaw") and the sentences saying so.
  std::vector<std::string> untested, notes;
  std::string recommendation;  // "this calibration" or "the initial calibration (INIT)"

  // Appends the checks; a contradiction becomes a reason, a quantity no check decided an entry
  // of `untested` and a note. Updates `accepted`.
  void AddChecks(std::vector<CheckResult> rows);
  // A quantity that the method sees only through a pattern other effects mimic (the epipolar
  // yaw: the x y term of the vertical disparity, which a warp of the rectified images has too) is
  // not the method's to vouch for: a move of it beyond `tolerance` (|move|, in `unit`) becomes a
  // reason when no independent check decided that quantity (it is in `untested`). `why` says
  // what the method cannot tell. Call after AddChecks; updates `accepted`. Returns true when the
  // move became a reason.
  bool RequireCheckedMove(const std::string& quantity, double move, double tolerance,
                          const std::string& unit, const std::string& why);
  // Sets `recommendation` from `accepted`; `init` is the initial CALDIR.
  void Recommend(const std::string& init);
  // {"accepted", "reasons", "held_out": {...figures}, "parameters": [{name, move, sigma, ratio,
  //  ok}], "rule": {...margins}, "checks": [...], "untested", "notes", "recommendation",
  //  "held_out_pairs" (when counted)}
  nlohmann::json ToJson() const;
};

// Coplanarity residual of each match under `rig` (pixels, scaled by `px_per_rad`; see the top
// of this file); NaN where a pixel cannot be unprojected.
std::vector<double> HeldOutResidualsPx(const std::vector<HeldOutMatch>& matches,
                                       const StereoRig& rig, double px_per_rad);

// The test. Throws InputError for bad options or a move with a negative/NaN sigma; never throws
// for too little data (that is "not accepted" with the reason).
Acceptance TestAcceptance(const std::vector<HeldOutMatch>& matches, const StereoRig& initial,
                          const StereoRig& updated, const std::vector<ParameterMove>& moves,
                          const AcceptanceOptions& options = {});

}  // namespace stereocal::selfcal
