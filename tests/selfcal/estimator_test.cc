// The shared robust problem's machinery (selfcal/estimator.h) on a problem with a closed-form
// answer: a straight line y = a + b x through points with one gross outlier.
// Ceres pulls in glog, whose CHECK macro would shadow Catch's: include it first and drop it.
#include <ceres/ceres.h>
#undef CHECK

#include <Eigen/Dense>
#include <array>
#include <catch2/catch.hpp>
#include <memory>
#include <vector>

#include "selfcal/estimator.h"

namespace stereocal::selfcal {
namespace {

struct LineResidual {
  LineResidual(double x_in, double y_in) : x(x_in), y(y_in) {}
  template <typename T>
  bool operator()(const T* line, T* r) const {
    r[0] = line[0] + line[1] * x - y;
    return true;
  }
  double x, y;
};

// Points on y = 1 + 0.5 x with a small alternating offset, the one at x = 5 replaced by 40.
std::vector<std::array<double, 2>> Points() {
  std::vector<std::array<double, 2>> p;
  for (int i = 0; i < 12; ++i) p.push_back({double(i), 1 + 0.5 * i + (i % 2 ? 0.01 : -0.01)});
  p[5][1] = 40;
  return p;
}

// Least squares of a + b x on the points but `skip`, by the normal equations (Eigen).
Eigen::Vector2d ClosedForm(const std::vector<std::array<double, 2>>& p, int skip) {
  Eigen::MatrixXd A(p.size() - 1, 2);
  Eigen::VectorXd y(p.size() - 1);
  int r = 0;
  for (int i = 0; i < static_cast<int>(p.size()); ++i) {
    if (i == skip) continue;
    A.row(r) << 1, p[i][0];
    y[r++] = p[i][1];
  }
  return (A.transpose() * A).ldlt().solve(A.transpose() * y);
}

}  // namespace

TEST_CASE("RunRobustStages: each stage is built from the last solution, a gate drops the outlier",
          "[selfcal]") {
  const auto p = Points();
  double line[2] = {0, 0};
  std::vector<int> use(p.size());
  for (size_t i = 0; i < p.size(); ++i) use[i] = static_cast<int>(i);
  std::unique_ptr<ceres::Problem> problem;
  RobustStages stages;  // 2 solves
  StageSettings settings;
  int built = 0;
  auto build = [&](int) {
    ++built;
    problem = std::make_unique<ceres::Problem>();
    for (int i : use)
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(new LineResidual(p[i][0], p[i][1])),
          nullptr, line);
    return StageProblem{problem.get(), LinearSolver::kDenseQr};
  };
  auto accept = [&](int, const StageOutcome& out) {
    REQUIRE(out.usable);
    std::vector<int> keep;
    for (int i : use)
      if (std::abs(line[0] + line[1] * p[i][0] - p[i][1]) < 5.0) keep.push_back(i);
    use = keep;
  };
  RunRobustStages(stages, settings, build, accept);
  CHECK(built == 2);
  CHECK(use.size() == p.size() - 1);
  const Eigen::Vector2d expected = ClosedForm(p, 5);
  CHECK(line[0] == Approx(expected[0]).epsilon(1e-9));
  CHECK(line[1] == Approx(expected[1]).epsilon(1e-9));
}

TEST_CASE("HoldConstantSubset keeps the held coordinates at their start", "[selfcal]") {
  const auto p = Points();
  double line[2] = {0, 0.5};  // slope held at 0.5: the intercept is the mean of y - 0.5 x
  ceres::Problem problem;
  double mean = 0;
  for (int i = 0; i < static_cast<int>(p.size()); ++i) {
    if (i == 5) continue;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(new LineResidual(p[i][0], p[i][1])),
        nullptr, line);
    mean += (p[i][1] - 0.5 * p[i][0]) / (p.size() - 1);
  }
  HoldConstantSubset(&problem, line, 2, {0});
  StageSettings tight;  // converged to the last digits: the closed form is checked to 1e-9
  tight.last_function_tolerance = tight.parameter_tolerance = tight.gradient_tolerance = 1e-15;
  const StageOutcome out = SolveStage({&problem, LinearSolver::kDenseQr}, tight, true);
  REQUIRE(out.usable);
  CHECK(line[1] == 0.5);
  CHECK(line[0] == Approx(mean).epsilon(1e-9));
}

}  // namespace stereocal::selfcal
