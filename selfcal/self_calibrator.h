// SRE self-calibration of a sea session: session folder + initial CALDIR -> CALDIR
// (docs/selfcal.md). Reads through core (Session, NavTrack, ReadCalDir), builds triplets
// (triplets.h), solves (sre_solver.h), writes a CALDIR (WriteCalDir) whose calibration.json holds
// values, 1-sigma, residual statistics, triplet counts per constellation and stage, timings and
// the observability report.
#pragma once

#include <optional>
#include <string>

#include "core/calibration_json.h"
#include "core/navigation.h"
#include "core/session.h"
#include "selfcal/independent_check.h"
#include "selfcal/triplets.h"

namespace stereocal::selfcal {

// Batch (one solve over the session) or incremental (per-epoch estimates in OUT/epochs.csv).
enum class RunMode { kBatch, kIncremental };
const OptionNames<RunMode>& RunModeNames();  // batch, incremental
// The focal lengths' prior: structured (focal_prior.h) or independent sigmas.
enum class FocalPriorForm { kStructured, kIndependent };
const OptionNames<FocalPriorForm>& FocalPriorNames();  // structured, independent

struct SelfCalibrationOptions {
  std::string session;     // session folder
  std::string init;        // initial CALDIR (e.g. the onshore reference)
  std::string out;         // output CALDIR
  std::string prior = "";  // CALDIR of the prior ("" = init), or "none"
  RunMode mode = RunMode::kBatch;
  std::string constellations = "sre1,sre2";
  std::string free = "default";  // ParseFreeParams syntax
  FocalPriorForm focal_prior = FocalPriorForm::kStructured;
  std::string robust = "cauchy:2";    // RobustLoss::Parse syntax
  std::string temporal_gap = "auto";  // N or auto (motion >= min_motion_m)
  double min_motion_m = 5.0;          // auto gap: median left-camera motion over the gap
  int max_auto_gap = 8;
  int frames = 0;                           // use the first N stereo pairs (0 = all)
  std::optional<double> pair_tolerance_ms;  // stereo pairing; default: session.yaml's, else 2 ms
  bool whiten = true;                       // false: thesis-like equal weights (ablation)
  // Robustness test: after matching, RANSAC and bucketing, replace this fraction of the
  // triplets (one of their three observations) and of the stereo matches (one side) by a uniform
  // random pixel, as the synthetic outlier test does. 0 in normal use.
  double inject_outliers = 0.0;
  unsigned inject_seed = 1;
  // Hold every 5th stereo pair back from the solve and test the result on it (acceptance.h):
  // calibration.json "accepted" / "acceptance".
  bool acceptance = true;
  bool force = false;
  bool verbose = false;
  // --threads: every parallel step of the run (features, matching, the solves); the library
  // functions below take it as an argument (results do not depend on it).
  int num_threads = 2;
  // --nav-error KEY=VALUES overrides of the navigation error model (NavErrorModel::Apply), in
  // order, after what nav0 states.
  std::vector<std::string> nav_error;
  // 1-sigma of the navigation's own distance scale, % (the held-out scale restraints' check,
  // nav_scale_check.h): KITTI's OXTS speed from positions and its recorded velocity differ by 2.4 %
  // (docs/real-data.md), so a nav track does not fix f * B to better than about 1 % by default.
  double nav_scale_sigma_pct = 1.0;
  // Checks of depth scale and yaw beyond the navigation (LiDAR, target GNSS), made by apps/
  // (independent_check.h); the held-out navigation check is added by the run itself.
  IndependentChecks independent_checks;
  CheckTolerances check_tolerances;
  MatchingOptions matching;
  SreSolveOptions solve;  // free_params and prior are filled from the fields above
  void Check() const;     // throws InputError
};

struct SelfCalibrationResult {
  CalibrationInfo info;  // calibration.json as written (without the CALDIR writer's keys)
  SreSolution solution;
};

// Runs the whole pipeline and writes options.out. `options` have passed Check() (the entry
// point's, once: apps/cmd_selfcal.cc; nothing below checks them again). Errors: InputError (bad
// session/nav/init, exit 2), RuntimeFailure (too few matched triplets in a named constellation,
// divergence: exit 1; the last state then goes to OUT.failed/last_state.json, never to OUT). Too
// few triplets left after the range and parallax gates is not an error: OUT then holds the initial
// calibration, "not accepted" with the reason.
SelfCalibrationResult RunSelfCalibration(const SelfCalibrationOptions& options);

// The acceptance test's moves (acceptance.h rule 2): every coordinate of sol.support (focal
// lengths as focal coordinates) from `initial`, with the 1-sigma the data support
// (DataSupportedMoveSigma of its prior and posterior sigma); without a prior, every free
// parameter with an unlimited sigma.
std::vector<ParameterMove> AcceptanceMoves(const SreSolution& sol, const RigState& initial);

// Every stereo pair with the left camera's pose and motion from the navigation (poses relative to
// the first pair's centre); every pair must lie inside the navigation's time span.
std::vector<StereoEpoch> NavEpochs(const NavTrack& nav, const Rigid3& body_from_cam0,
                                   const std::vector<StereoPairFiles>& pairs);
// --temporal-gap, or the smallest gap whose median left-camera motion is >= min_motion_m
// (docs/selfcal.md: the per-epoch nav error is a large fraction of a 1.5 m step).
int TemporalGap(const SelfCalibrationOptions& options, const std::vector<StereoEpoch>& epochs);

// Prior sigmas for the free parameters: the prior CALDIR's calibration.json 'state' (names/sigma,
// as stereocal calibrate and selfcal write; ParseCalibrationInfo) added in quadrature to
// DefaultDriftSigma; parameters it lacks (or whose sigma is not finite) get DefaultDriftSigma
// alone. The reference's right_from_left rt sigmas map to
// pitch (rx), yaw (ry), roll (rz), ty, tz to first order.
// structured_focal: the four focal lengths' prior as common scale, ratio and aspects
// (focal_prior.h, MakeFocalPrior), used by the solve when all four are free.
PriorSpec PriorFromCalibrationInfo(const CalibrationInfo& info, const RigState& mean,
                                   const std::vector<std::string>& free_params,
                                   bool structured_focal = true);

}  // namespace stereocal::selfcal
