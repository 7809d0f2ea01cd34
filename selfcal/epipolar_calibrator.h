// Epipolar (navigation-free) self-calibration: re-estimates only what stereo matches alone can
// see - the right camera's rotation relative to the left one, the right/left focal ratio and
// optionally the right principal point - from the coplanarity of stereo matches
// (epipolar_cost.h), keeping the initial calibration otherwise (docs/epipolar.md). Needs no
// navigation, no camera mounting and no temporal matching. Batch: one robust Ceres solve with
// Gaussian priors, covariance and an observability report. Incremental: a filter over the epochs
// with a random-walk state (the rig may drift within a session), each epoch's estimate in
// OUT/epochs.csv. Both end with the do-no-harm acceptance test on held-out pairs (acceptance.h).
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration_json.h"
#include "selfcal/acceptance.h"
#include "selfcal/epipolar_consider.h"
#include "selfcal/epipolar_cost.h"
#include "selfcal/self_calibrator.h"
#include "selfcal/triplets.h"
#include "selfcal/uncertainty.h"

namespace stereocal::selfcal {

// Parameter names, in state order: roll pitch yaw right.focal_ratio right.cx right.cy.
const std::vector<std::string>& EpipolarParamNames();
// --free for this method: "default" (roll pitch yaw right.focal_ratio), "all", "rotation",
// single names, "-NAME" removes. Names stereo matches cannot see (left.*, fx, ty, ...) are an
// InputError that says so.
std::vector<std::string> ParseEpipolarFree(const std::string& spec);

// State <-> rig. The rig's other parameters come from `initial`.
std::array<double, kEpipolarStateSize> EpipolarStateFromRig(const StereoRig& rig);
StereoRig RigFromEpipolarState(const StereoRig& initial,
                               const std::array<double, kEpipolarStateSize>& x);
EpipolarFixed EpipolarFixedFromRig(const StereoRig& rig);

struct EpipolarSolveOptions {
  std::vector<std::string> free_params;  // default ParseEpipolarFree("default")
  bool prior_enabled = true;
  std::array<double, kEpipolarStateSize> prior_mean{};
  std::map<std::string, double> prior_sigma;  // every free parameter needs one when enabled
  RobustLoss robust;                          // in whitened units
  double pixel_sigma = 0.5;                   // px, keypoint noise per image and axis
  RobustStages stages;  // solves with one fixed sigma, their residual gate and inlier threshold
  int max_iterations = 100;
  // Incremental mode: random walk of the state per epoch (1-sigma step).
  double rotation_walk_deg = 0.001;
  double focal_ratio_walk = 1e-5;
  double principal_point_walk_px = 0.01;
  // Uncertainty of the held parameters (epipolar_consider.h); its consider covariance is added to
  // the batch solve's posterior. Empty: none (no prior calibration).
  HeldUncertainty held;
  // The hold rule (uncertainty.h HoldReason): the systematic floor per keypoint (px RMS; the
  // floor measured from the residuals' structure is used where it is larger) and whether a
  // coordinate that is not decided by the data is held at the prior and the problem solved again.
  double systematic_px = 0.01;
  bool hold = true;
  void Check() const;  // throws InputError
};

struct EpipolarSolution {
  std::array<double, kEpipolarStateSize> x{};
  std::vector<std::string> free_params;
  // 1-sigma and covariance (free_params order): the posterior (scaled by max(1, variance factor))
  // plus the held parameters' consider covariance.
  std::map<std::string, double> sigma;
  Eigen::MatrixXd covariance;
  Eigen::MatrixXd consider_covariance;  // that share alone (empty: none)
  double variance_factor = 1;
  int used = 0, inliers = 0;
  double median_abs_before_px = 0, median_abs_after_px = 0, rms_after_px = 0;  // inliers
  // Per free parameter (uncertainty.h), from the solve before any coordinate was held.
  std::vector<CoordinateSupport> observability;
  // RMS (px) of the coplanarity residuals' smooth structure beyond the model (uncertainty.h
  // StructuredResidualRms), and the systematic floor used (px of the residual).
  double structured_residual_px = 0, systematic_floor_px = 0;
  std::string weakest_direction;  // e.g. "right.cx against yaw: data-only 1-sigma 3.2 prior sigmas"
  int iterations = 0;
  std::string termination;
  double seconds = 0;
};

// Fewer stereo matches than this for a solve (or a filter update): too little redundancy over up
// to 6 parameters to reject outliers.
constexpr int kMinEpipolarMatches = 20;

// Batch solve on the matches (already matched and verified), with `options` as
// EpipolarSolveOptions::Check accepted them (the run checks them once, before matching). Throws
// RuntimeFailure when fewer than kMinEpipolarMatches remain (the images did not match: as SRE's
// too few matched triplets) or the solve fails.
EpipolarSolution SolveEpipolar(const std::vector<StereoMatch>& matches, const StereoRig& initial,
                               const EpipolarSolveOptions& options, int num_threads);

// Filtered per-epoch estimate: predict (random walk), update with the epoch's matches by a
// robust Ceres solve with the prediction as a Gaussian prior (an iterated EKF step). Epochs are
// the distinct StereoMatch::epoch values in increasing order.
struct EpipolarEpoch {
  int epoch = 0, matches = 0;
  std::array<double, kEpipolarStateSize> x{};
  std::map<std::string, double> sigma;
};
EpipolarSolution SolveEpipolarIncremental(const std::vector<StereoMatch>& matches,
                                          const StereoRig& initial,
                                          const EpipolarSolveOptions& options,
                                          const std::function<void(const EpipolarEpoch&)>& on_epoch,
                                          int num_threads);

// The whole command: session (no navigation needed) + initial CALDIR -> CALDIR. Takes the
// selfcal options (session, init, out, prior, mode, free, robust, frames, pixel sigma, matching,
// inject_outliers, acceptance, force, verbose); the CLI refuses the SRE-only ones (apps/
// cmd_selfcal.cc). Errors as RunSelfCalibration.
struct EpipolarCalibrationResult {
  CalibrationInfo info;  // calibration.json as written (without the CALDIR writer's keys)
  EpipolarSolution solution;
  Acceptance acceptance;
};
// max_pairs (batch mode only): use at most this many stereo pairs, evenly spaced over the session
// (0: all). Features dominate the time and the rotation is overdetermined by a few thousand
// matches, so a batch solve needs no more (docs/epipolar.md); the incremental mode uses every
// pair, since it follows the rig over time.
struct EpipolarRunOptions {
  int max_pairs = 40;
};
EpipolarCalibrationResult RunEpipolarCalibration(const SelfCalibrationOptions& options,
                                                 const EpipolarRunOptions& run = {});

}  // namespace stereocal::selfcal
