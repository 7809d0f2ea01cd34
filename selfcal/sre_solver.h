// SRE problem and its Ceres solve (docs/selfcal.md): one whitened scale-restraint residual per
// triplet plus one whitened coplanarity residual per stereo match, robust loss on these data
// residuals, quadratic Gaussian priors in their own residual blocks, fixed parameters through
// SubsetManifold (named in SreSolveOptions::free_params). Weights (first-order sigmas) are computed
// from the current estimate, held fixed within a solve and refreshed between solves.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "selfcal/estimator.h"
#include "selfcal/focal_prior.h"
#include "selfcal/nav_error.h"
#include "selfcal/option_names.h"
#include "selfcal/rig_state.h"
#include "selfcal/uncertainty.h"

namespace stereocal::selfcal {

enum class Constellation : int { kSre1 = 0, kSre2 = 1 };
constexpr int kNumConstellations = 2;
const char* ConstellationName(Constellation c);  // "sre1", "sre2"

// Three observations of one landmark: obs[0] = a, obs[1] = b (common image), obs[2] = c.
// (a, b) is a stereo pair (same epoch), (c, b) a temporal pair of the same camera.
//   SRE1 at epoch k: (R_k, L_k, L_k-gap);   SRE2: (L_k-gap, R_k-gap, R_k).
struct Triplet {
  Constellation constellation = Constellation::kSre1;
  int epoch = 0;  // k, the later epoch
  ObsGeometry obs[3];
};

struct StereoMatch {
  int epoch = 0;
  Eigen::Vector2d ql = Eigen::Vector2d::Zero(), qr = Eigen::Vector2d::Zero();
};

struct SreData {
  std::vector<Triplet> triplets;
  std::vector<StereoMatch> stereo_matches;  // coplanarity residuals
  // Time of each epoch (seconds from the first), for the Gauss-Markov navigation prior; empty:
  // epochs 1 s apart.
  std::vector<double> epoch_time_s;
  // Pose and motion of each epoch (for the right camera delay in the coplanarity residual); empty:
  // no motion.
  std::vector<EpochPose> epoch_poses;
};

struct PriorSpec {
  bool enabled = true;
  RigState mean;
  std::map<std::string, double> sigma;  // per parameter name; every free parameter needs one
  // Structured prior on the four focal lengths (focal_prior.h); used instead of their individual
  // sigmas when enabled and all four are free.
  FocalPrior focal;
};

// The navigation corrections' prior (SreSolveOptions::nav_prior).
enum class NavPriorForm { kGaussMarkov, kWhite };
const OptionNames<NavPriorForm>& NavPriorNames();  // gauss-markov, white

struct SreSolveOptions {
  std::vector<std::string> free_params;  // names (rig_state.h); default: ParseFreeParams("default")
  PriorSpec prior;
  RobustLoss robust;
  bool whiten = true;  // false: one constant sigma per residual kind (the median), thesis-like
  // Per-epoch navigation corrections (rotation vector + position offset of each epoch's pose),
  // estimated with a Gaussian prior: the relative-motion error of GNSS/INS between epochs
  // (decimetres in the simulator's Gauss-Markov model) is common to all triplets of an epoch
  // pair, so it does not average out over triplets and otherwise biases fx and yaw.
  bool estimate_nav = true;
  // The corrections' prior: "gauss-markov" (nav_error: one correlated process over the session,
  // NavPriorCost chain) or "white" (independent per epoch, nav_position_sigma and
  // nav_attitude_sigma_deg per axis; the earlier model, kept for the ablation).
  NavPriorForm nav_prior = NavPriorForm::kGaussMarkov;
  NavErrorModel nav_error;
  double nav_position_sigma = 0.15;      // m per axis ("white")
  double nav_attitude_sigma_deg = 0.01;  // deg per axis ("white")
  bool use_coplanarity = true;
  double pixel_sigma = 0.5;    // px, keypoint noise
  double motion_sigma = 0.01;  // m per axis, white relative-motion error left after the corrections
  double min_range = 2.0;      // m: triplets closer than this (or behind) are dropped
  double max_range = 2000.0;   // m
  double max_relative_sigma =
      0.2;                   // sigma of the log range ratio above this: near-parallel rays, dropped
  int max_iterations = 100;  // LM iterations per solve
  RobustStages stages;  // solves with refreshed weights, their residual gate and inlier threshold
  // Triplets whose pairs are off their epipolar planes are left out (sre_cost.h
  // TripletEpipolarPx; the scale restraint triangulates inside the plane and does not see such an
  // observation). The stereo pair: more than initial_epipolar_gate_px before the first solve, more
  // than reject_threshold x pixel_sigma x sqrt(2) pixels (the coplanarity gate) after it; clean
  // s2-facade stereo pairs are 0.04 px median, 0.5 px at the 99th percentile. The temporal pair:
  // more than temporal_epipolar_gate_px always, because its epipolar geometry rests on the
  // navigation, which nothing in the solve makes coplanar (clean s2-facade triplets after the
  // corrections: 3.6 px median, 17.3 px at the 99th percentile; calibration.json
  // residuals.epipolar_px). Without the gates, 20 % injected outliers on s2-facade moved fy by
  // -0.23 %.
  bool epipolar_gate = true;
  double initial_epipolar_gate_px = 10.0;
  double temporal_epipolar_gate_px = 30.0;
  bool compute_covariance = true;
  // After the solve, coordinates whose data-only sigma exceeds their prior sigma are held at the
  // prior and the solve is repeated; their reported sigma is the prior's (CoordinateSupport).
  bool hold_unsupported = true;
  // Systematic keypoint error (px RMS, e.g. the refinement's fixed-point interpolation error, a
  // detector's scale-space bias) that the hold decision allows for (CoordinateSupport); 0: off.
  // Why: on a voyage that moves along the baseline the common focal scale changes the
  // observations by a few millipixels per 0.1 %, so its statistical data sigma (shrinking with
  // the number of residuals) overstates what the data can tell (docs/selfcal.md).
  double systematic_px = 0.01;
  // Depth split of the scale restraints (docs/selfcal.md "The depth split"): after the solve,
  // the triplets are cut at depth_split_m of stereo depth (0: their median), each half is solved
  // from the solution with everything else as in the full solve (all coplanarity residuals, the
  // priors, the navigation corrections), and each focal coordinate's disagreement between the
  // halves beyond their data sigmas (uncertainty.h SplitSystematicSigma) becomes its systematic
  // sigma where it exceeds the keypoint floor's (and once one is held, the halves are solved
  // again with it held for the others: sre_internal.h FocalDepthSplits). Why: on a forward drive
  // the common scale is decided by angles, and near points whose image motion is not rigid moved it
  // by -1 % on a real drive where the far points alone did not (docs/real-data.md); neither a time
  // split nor the held-out navigation check (the focal cancels from it) sees that.
  bool depth_split = true;
  double depth_split_m = 0;
  bool verbose = false;
  void Check() const;  // throws InputError
};

struct ResidualStats {
  int count = 0;
  double rms_whitened = 0, median_abs_whitened = 0;
  double rms_raw = 0, median_abs_raw = 0;  // SRE: log range ratio; coplanarity: px
};

// One weakly observed direction of the parameter space (eigenvector of the data-only whitened
// J^T J, in units of each parameter's prior sigma).
struct WeakDirection {
  double data_sigma_in_prior_sigmas =
      0;              // 1/sqrt(eigenvalue): > 1 means the data see it less than the prior
  std::string words;  // e.g. "right cx against relative yaw"
  std::vector<std::pair<std::string, double>> components;  // the largest, signed
};

// Gauss-Newton information (J^T J of whitened residuals) at the solution over the free rig
// parameters (free_params order) followed by the navigation corrections (6 per epoch), split
// into the data rows (robust loss applied), the corrections' prior rows and the rig priors' rows.
// The observability report and the systematic-error support are computed from it.
struct SolveInformation {
  Eigen::MatrixXd data, nav_prior, rig_prior;
  int data_rows = 0, num_rig = 0;
  // Whitened RMS of the coplanarity residuals' structure beyond the model (the floor's measure).
  double structured_coplanarity = 0;
};

struct SreSolution {
  RigState state;
  std::vector<std::string> free_params;
  std::map<std::string, double> sigma;  // 1-sigma of the free parameters
  Eigen::MatrixXd covariance;           // free_params order
  double variance_factor = 1;  // a posteriori sigma0^2 (covariance is scaled by max(1, it))
  ResidualStats sre_before, sre_after, coplanarity_before, coplanarity_after;
  // Epipolar distances (TripletEpipolarPx, px) of the used triplets' stereo and temporal pairs at
  // the solution: median and 99th percentile (what the epipolar gates are set against).
  double epipolar_stereo_px[2] = {0, 0}, epipolar_temporal_px[2] = {0, 0};
  int used[kNumConstellations] = {0, 0};     // triplets that passed the geometric gates
  int inliers[kNumConstellations] = {0, 0};  // |whitened| < inlier_threshold after the solve
  int coplanarity_used = 0, coplanarity_inliers = 0;
  int iterations = 0;
  std::string termination;
  std::vector<WeakDirection> weakest;        // ascending data information
  std::vector<CoordinateSupport> support;    // every free parameter and focal coordinate
  std::vector<CoordinateSplit> depth_split;  // focal coordinates, near / far (options.depth_split)
  SolveInformation information;
  std::vector<std::array<double, 6>>
      nav_corrections;  // per epoch: rotation vector (rad), offset (m)
  double nav_position_correction_rms = 0, nav_attitude_correction_rms_deg = 0;
  double seconds = 0;
};

// A solve that failed (divergence, unusable solution): carries the last state so a caller may
// save it beside the output, never as a valid result.
class SolveFailure : public RuntimeFailure {
 public:
  SolveFailure(const std::string& what, RigState last)
      : RuntimeFailure(what), last_state(std::move(last)) {}
  RigState last_state;
};

// Batch solve. Throws SolveFailure on divergence, InsufficientData when a constellation in use
// has too few triplets left after the range and parallax gates (named), InputError on bad
// options.
SreSolution SolveSre(const SreData& data, const RigState& init, const SreSolveOptions& options,
                     int num_threads);

// Incremental: epoch by epoch (triplets with epoch <= k), each solve warm-started from the last
// with at most options.max_iterations iterations and weights refreshed per epoch. `on_epoch` gets
// every epoch's estimate. Returns the final solution (covariance etc. from the last epoch).
struct EpochEstimate {
  int epoch = 0;
  int num_triplets = 0;
  RigState state;
};
SreSolution SolveSreIncremental(const SreData& data, const RigState& init,
                                const SreSolveOptions& options,
                                const std::function<void(const EpochEstimate&)>& on_epoch,
                                int num_threads);

// Raw residuals of the data at a state (for tests and reports): SRE per triplet, coplanarity per
// stereo match; NaN where outside the domain.
std::vector<double> SreResiduals(const SreData& data, const RigState& s);
std::vector<double> CoplanarityResiduals(const SreData& data, const RigState& s);

}  // namespace stereocal::selfcal
