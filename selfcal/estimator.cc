#include "selfcal/estimator.h"

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace stereocal::selfcal {

RobustLoss RobustLoss::Parse(const std::string& spec) {
  RobustLoss l;
  if (spec == "none") {
    l.kind = Kind::kNone;
    return l;
  }
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  if (kind == "cauchy")
    l.kind = Kind::kCauchy;
  else if (kind == "huber")
    l.kind = Kind::kHuber;
  else
    throw InputError("--robust: '" + spec + "' is not cauchy:S, huber:S or none");
  if (colon != std::string::npos) {
    try {
      size_t used = 0;
      l.scale = std::stod(spec.substr(colon + 1), &used);
      if (used != spec.size() - colon - 1) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw InputError("--robust: scale in '" + spec + "' is not a number");
    }
  }
  if (!(l.scale > 0)) throw InputError("--robust: scale must be positive in '" + spec + "'");
  return l;
}

std::string RobustLoss::ToString() const {
  if (kind == Kind::kNone) return "none";
  std::ostringstream s;
  s << (kind == Kind::kCauchy ? "cauchy:" : "huber:") << scale;
  return s.str();
}

ceres::LossFunction* MakeLoss(const RobustLoss& robust) {
  if (robust.kind == RobustLoss::Kind::kCauchy) return new ceres::CauchyLoss(robust.scale);
  if (robust.kind == RobustLoss::Kind::kHuber) return new ceres::HuberLoss(robust.scale);
  return nullptr;
}

namespace {

ceres::LinearSolverType CeresLinearSolver(LinearSolver s) {
  switch (s) {
    case LinearSolver::kDenseNormalCholesky:
      return ceres::DENSE_NORMAL_CHOLESKY;
    case LinearSolver::kSparseNormalCholesky:
      return ceres::SPARSE_NORMAL_CHOLESKY;
    case LinearSolver::kDenseQr:
      break;
  }
  return ceres::DENSE_QR;
}

}  // namespace

StageOutcome SolveStage(const StageProblem& problem, const StageSettings& settings, bool last) {
  ceres::Solver::Options so;
  so.linear_solver_type = CeresLinearSolver(problem.solver);
  so.max_num_iterations = settings.max_iterations;
  so.num_threads = settings.num_threads;
  so.function_tolerance = last ? settings.last_function_tolerance : settings.function_tolerance;
  so.parameter_tolerance = settings.parameter_tolerance;
  so.gradient_tolerance = settings.gradient_tolerance;
  so.minimizer_progress_to_stdout = settings.verbose;
  so.logging_type = settings.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem.problem, &summary);
  StageOutcome out;
  out.usable = summary.IsSolutionUsable();
  out.iterations = static_cast<int>(summary.iterations.size());
  out.termination = ceres::TerminationTypeToString(summary.termination_type);
  out.message = summary.message;
  if (settings.verbose) out.report = summary.FullReport();
  return out;
}

void RunRobustStages(const RobustStages& stages, const StageSettings& settings,
                     const std::function<StageProblem(int stage)>& build,
                     const std::function<void(int stage, const StageOutcome&)>& accept) {
  for (int stage = 0; stage < stages.outer_iterations; ++stage) {
    const StageProblem problem = build(stage);
    accept(stage, SolveStage(problem, settings, stage + 1 == stages.outer_iterations));
  }
}

void HoldConstantSubset(ceres::Problem* problem, double* block, int size,
                        const std::vector<int>& free_offsets) {
  std::vector<int> constant;
  for (int i = 0; i < size; ++i)
    if (std::find(free_offsets.begin(), free_offsets.end(), i) == free_offsets.end())
      constant.push_back(i);
  if (!constant.empty()) problem->SetManifold(block, new ceres::SubsetManifold(size, constant));
}

double UpperMedian(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

}  // namespace stereocal::selfcal
