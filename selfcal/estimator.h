// The robust problem both self-calibrations solve (SRE: sre_solver.cc, epipolar:
// epipolar_solver.cc): the robust loss on the whitened data residuals and the residual
// statistics that set the outlier gates and are reported. The priors, the constant parameter
// subsets and the staged reweighting are still each method's own (docs/selfcal.md "What the two
// methods share, and what they still do differently").
#pragma once

#include <string>
#include <vector>

// Declared, not included: Ceres pulls in glog, whose CHECK macro would clash with Catch2's in the
// tests that include the solvers' headers.
namespace ceres {
class LossFunction;
}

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

// The Ceres loss for `robust`; null for none. The caller (or the problem it is given to) owns it.
ceres::LossFunction* MakeLoss(const RobustLoss& robust);

// The element at size / 2 of the sorted values (for an even count the upper of the two middle
// ones; the acceptance test's statistic averages them instead); 0 for none.
double UpperMedian(std::vector<double> v);

}  // namespace stereocal::selfcal
