// The robust problem both self-calibrations solve (SRE: sre_solver.cc, epipolar:
// epipolar_solver.cc): the robust loss on the whitened data residuals, the staged reweighting
// loop with its LM solves, the constant parameter subsets and the residual statistics that set
// the outlier gates and are reported. Each method supplies its residuals, priors and weights per
// stage and its settings (docs/selfcal.md "What the two methods share, and what they still do
// differently").
#pragma once

#include <functional>
#include <string>
#include <vector>

// Declared, not included: Ceres pulls in glog, whose CHECK macro would clash with Catch2's in the
// tests that include the solvers' headers.
namespace ceres {
class LossFunction;
class Problem;
}  // namespace ceres

namespace stereocal::selfcal {

// Robust loss on the data residuals only (priors are never under it).
struct RobustLoss {
  enum class Kind { kNone, kCauchy, kHuber };
  Kind kind = Kind::kCauchy;
  double scale = 2.0;  // in whitened units (sigmas)
  // "cauchy:2", "huber:1.5", "none"; throws InputError.
  static RobustLoss Parse(const std::string& spec);
  std::string ToString() const;
};

// The staged reweighting of the robust problem: `outer_iterations` robust solves, each from the
// last one's solution, the residuals beyond `reject_threshold` whitened sigmas there left out of
// the next; at the end those below `inlier_threshold` are the inliers (counts, variance factor).
// SRE also refreshes its weights from the estimate between the solves; the epipolar method's
// weight is one fixed sigma.
struct RobustStages {
  int outer_iterations = 2;
  double inlier_threshold = 3.0;
  double reject_threshold = 5.0;
};

// The linear solver of a stage's LM steps (the method's: its problem's shape decides).
enum class LinearSolver { kDenseQr, kDenseNormalCholesky, kSparseNormalCholesky };

// LM settings of the stages, per method: SRE stops every solve but the last loosely (they only
// set the next one's weights and gate; sre_solver.cc), the epipolar method's small state affords
// tight tolerances throughout.
struct StageSettings {
  int max_iterations = 100;
  int num_threads = 1;
  double function_tolerance = 1e-10;       // relative cost decrease, every solve but the last
  double last_function_tolerance = 1e-10;  // the last solve's
  double parameter_tolerance = 1e-12;
  double gradient_tolerance = 1e-10;
  bool verbose = false;  // LM progress on stdout and the full report in StageOutcome::report
};

// What one stage's solve reports.
struct StageOutcome {
  bool usable = false;  // the solution may be used (ceres IsSolutionUsable)
  int iterations = 0;
  std::string termination;  // CONVERGENCE, NO_CONVERGENCE, ...
  std::string message;
  std::string report;  // the full report, when verbose
};

// One stage's problem (owned by the method, alive until its accept step) and linear solver.
struct StageProblem {
  ceres::Problem* problem = nullptr;
  LinearSolver solver = LinearSolver::kDenseQr;
};

// One LM solve of `problem`; `last` selects the last stage's function tolerance.
StageOutcome SolveStage(const StageProblem& problem, const StageSettings& settings, bool last);

// The staged reweighting: for each of stages.outer_iterations solves, `build(stage)` sets up the
// problem from the last solution (the method's selection, weights, outlier gate and priors), it
// is solved, and `accept(stage, outcome)` takes the solution or throws.
void RunRobustStages(const RobustStages& stages, const StageSettings& settings,
                     const std::function<StageProblem(int stage)>& build,
                     const std::function<void(int stage, const StageOutcome&)>& accept);

// Holds the coordinates of `block` (of `size`) that are not in `free_offsets` constant (a
// SubsetManifold); nothing when all are free. A block with none free is the caller's to hold.
void HoldConstantSubset(ceres::Problem* problem, double* block, int size,
                        const std::vector<int>& free_offsets);

// The Ceres loss for `robust`; null for none. The caller (or the problem it is given to) owns it.
ceres::LossFunction* MakeLoss(const RobustLoss& robust);

// The element at size / 2 of the sorted values (for an even count the upper of the two middle
// ones; the acceptance test's statistic averages them instead); 0 for none.
double UpperMedian(std::vector<double> v);

}  // namespace stereocal::selfcal
