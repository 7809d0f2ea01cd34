// The SRE solve's building blocks (sre_solver.cc runs them): the selection of the residuals with
// their weights and gates (sre_selection.cc) and the weighted Ceres problem with its priors and
// constant subsets (sre_problem.cc). Internal to selfcal: only sre_*.cc include it.
#pragma once

#include <ceres/ceres.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "selfcal/sre_cost.h"
#include "selfcal/sre_solver.h"

namespace stereocal::selfcal::sre_internal {

// Select()'s max_epoch when every epoch's triplets take part (batch solves).
constexpr int kAllEpochs = 1 << 30;
// Fewer usable triplets than this in a constellation that has some: its gates left too little to
// be worth a solve (refused with the counts, RuntimeFailure).
constexpr int kMinUsableTriplets = 10;

// A data residual with its weight for one solve.
struct Weighted {
  int index = 0;     // triplet or stereo-match index
  double sigma = 1;  // raw units
  double raw = 0;    // residual at the state the weight was computed from
};

struct Selection {
  std::vector<Weighted> sre, cop;
  int used[kNumConstellations] = {0, 0};
};

// Per epoch: the navigation correction's rotation vector (rad) and offset (m).
using Corrections = std::vector<std::array<double, 6>>;

// What a selection leaves out besides the range and parallax gates; the defaults leave out
// nothing (the statistics at the solution).
struct SelectionGates {
  int max_epoch = kAllEpochs;  // triplets and stereo matches of later epochs are left out
  // > 0: residuals beyond that many sigmas at the state are left out (gross outliers after a
  // first robust solve; a Cauchy loss still pulls on them, e.g. on the focal length through the
  // pixel-scaled coplanarity residual).
  double reject_sigmas = 0;
  // > 0: triplets whose stereo pair is farther than that from its epipolar plane, or whose
  // temporal pair is farther than temporal_epipolar_gate_px, are left out (TripletEpipolarPx:
  // the scale restraint does not see an off-plane observation).
  double epipolar_gate_px = 0;
};

int NumEpochs(const SreData& data);
LeftFrameMotion MotionOf(const SreData& data, int epoch);
SelectionGates FirstSolveGates(const SreSolveOptions& o, int max_epoch = kAllEpochs);
SelectionGates LaterSolveGates(const SreSolveOptions& o, int max_epoch = kAllEpochs);
// Gates and weights at state s. Triplets outside the domain, behind the cameras, out of the range
// window or with near-parallel rays (sigma large against the range) are dropped, and what `gates`
// names.
Selection Select(const SreData& data, const RigState& s, const Corrections& corr,
                 const SreSolveOptions& o, const SelectionGates& gates = {});
ResidualStats Stats(const std::vector<Weighted>& w);
// Throws InsufficientData when a constellation in use has too few usable triplets.
void CheckCounts(const Selection& sel, const SreData& data);

// Free coordinates of each block, from the parameter names.
struct FreeLayout {
  std::vector<int> free_index[kNumBlocks];
  std::vector<std::string> names;  // tangent-space order: blocks in order, offsets ascending
};

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> data_ids;
  std::vector<double*> free_blocks;                   // non-constant rig blocks, in block order
  std::vector<double*> nav_blocks;                    // estimated navigation corrections
  std::vector<ceres::ResidualBlockId> nav_prior_ids;  // their prior (white or Gauss-Markov)
  std::vector<ceres::ResidualBlockId> rig_prior_ids;  // the rig parameters' priors
  // The coplanarity residuals among data_ids and their left pixels (the systematic floor's
  // measurement, SolveInformation::structured_coplanarity).
  std::vector<ceres::ResidualBlockId> coplanarity_ids;
  std::vector<Eigen::Vector2d> coplanarity_left_px;
};

FreeLayout Layout(const RigState& s, const std::vector<std::string>& free_params);
bool IsFree(const SreSolveOptions& o, const std::string& name);
// The structured focal prior applies when it is set up and all four focal lengths are free.
bool FocalStructured(const SreSolveOptions& o);
// The weighted problem at state *s and corrections *corr (both are its parameter blocks).
Built Build(const SreData& data, RigState* s, Corrections* corr, const Selection& sel,
            const FreeLayout& layout, const SreSolveOptions& o);
// Gauss-Newton information at the solution (SolveInformation); false when it cannot be evaluated.
bool EvaluateInformation(ceres::Problem& P, const Built& b, const FreeLayout& layout,
                         int num_threads, SolveInformation* out);

// Prior sigma of a parameter (its individual sigma) or of a focal coordinate.
double PriorSigmaOf(const SreSolveOptions& o, const std::string& name);
// Gradient of a coordinate (a parameter or a focal coordinate) with respect to the free
// parameters (sol.free_params order) and the direction that changes it alone by one unit.
void CoordinateVectors(const SreSolution& sol, const std::string& name, Eigen::VectorXd* grad,
                       Eigen::VectorXd* dir);
// The solve without the hold rule (SolveSre holds and re-solves on top of it); uncertainty:
// covariance and observability too; start_corrections: the navigation corrections to start from
// (none: zero).
SreSolution SolveSreUnheld(const SreData& data, const RigState& init, const SreSolveOptions& o,
                           int num_threads, bool uncertainty = true,
                           const Corrections* start_corrections = nullptr);

// The focal coordinates `held` holds and `before` did not, moved to the prior mean in *start.
void MoveHeldFocalToPrior(const SreSolveOptions& before, const SreSolveOptions& held,
                          RigState* start);

// SreSolveOptions::depth_split (sre_depth_split.cc): the focal coordinates from the triplets
// nearer and farther than the cut, each half solved from `sol` (the unheld solution) with
// everything else as in the full solve; each split's systematic sigma goes into its coordinate's
// support where it exceeds the floor's, with split_sigmas / split and the hold decision taken
// again (`support`). When that holds a focal coordinate, the halves are solved again with it
// held and the coordinates still free are tested on them: with the common scale held, the pixel
// aspects can carry the same move (fx down, fy up). One split per coordinate tested, from the
// last round that tested it. Never throws for too little data: the note says why it was not
// tested.
std::vector<CoordinateSplit> FocalDepthSplits(const SreData& data, const SreSolution& sol,
                                              const SreSolveOptions& o, int num_threads,
                                              std::vector<CoordinateSupport>* support);

}  // namespace stereocal::selfcal::sre_internal
