#include "selfcal/focal_prior.h"

#include <ceres/ceres.h>

#include <Eigen/LU>
#include <cmath>

#include "selfcal/rig_state.h"

namespace stereocal::selfcal {

const char* const kFocalCoordNames[kNumFocalCoords] = {"focal.scale", "focal.ratio", "left.aspect",
                                                       "right.aspect"};

Eigen::Matrix4d FocalCoordMatrix() {
  Eigen::Matrix4d A;
  A << 0.5, 0.5, 0, 0,       //
      -0.5, -0.5, 0.5, 0.5,  //
      -1, 1, 0, 0,           //
      0, 0, -1, 1;
  return A;
}

namespace {

Eigen::Vector4d Focals(const RigState& s) {
  return Eigen::Vector4d(s.left[0], s.left[1], s.right[0], s.right[1]);
}

struct FocalPriorFunctor {
  Eigen::Matrix4d A;
  Eigen::Vector4d mean_log, inv_sigma;
  template <typename T>
  bool operator()(T const* const* blocks, T* r) const {
    using std::log;
    const T* left = blocks[0];
    const T* right = blocks[1];
    const T u[4] = {log(left[0]) - mean_log[0], log(left[1]) - mean_log[1],
                    log(right[0]) - mean_log[2], log(right[1]) - mean_log[3]};
    for (int h = 0; h < 4; ++h) {
      r[h] = T(0);
      for (int i = 0; i < 4; ++i) r[h] += A(h, i) * u[i];
      r[h] *= inv_sigma[h];
    }
    return true;
  }
};

}  // namespace

FocalPrior MakeFocalPrior(const RigState& mean, const std::array<double, 4>& ref) {
  FocalPrior p;
  p.enabled = true;
  const Eigen::Vector4d f = Focals(mean);
  for (int i = 0; i < 4; ++i) p.mean_log[i] = std::log(f[i]);
  const double common = 0.005, own = 0.003, aspect = 1e-4;
  double ref2 = 0;
  for (double s : ref) ref2 += s * s;
  // The left camera's scale: the common drift and its own, and its reference sigmas (the prior's
  // correlation with the ratio, -own^2, is left out: the prior stays diagonal in the coordinates).
  p.sigma[0] = std::sqrt(common * common + own * own + (ref[0] * ref[0] + ref[1] * ref[1]) / 4);
  p.sigma[1] = std::sqrt(2 * own * own + ref2 / 4);
  p.sigma[2] = std::sqrt(aspect * aspect + ref[0] * ref[0] + ref[1] * ref[1]);
  p.sigma[3] = std::sqrt(aspect * aspect + ref[2] * ref[2] + ref[3] * ref[3]);
  return p;
}

ceres::CostFunction* MakeFocalPriorCost(const FocalPrior& p, int n) {
  auto* f = new FocalPriorFunctor;
  f->A = FocalCoordMatrix();
  for (int h = 0; h < 4; ++h) {
    f->mean_log[h] = p.mean_log[h];
    f->inv_sigma[h] = 1.0 / (p.sigma[h] * (p.held[h] ? kHeldFraction : 1.0));
  }
  auto* cost = new ceres::DynamicAutoDiffCostFunction<FocalPriorFunctor, 8>(f);
  cost->AddParameterBlock(n);
  cost->AddParameterBlock(n);
  cost->SetNumResiduals(4);
  return cost;
}

Eigen::Vector4d FocalCoordGradient(const RigState& s, int h) {
  return FocalCoordMatrix().row(h).transpose().cwiseQuotient(Focals(s));
}

Eigen::Vector4d FocalCoordDirection(const RigState& s, int h) {
  return FocalCoordMatrix().inverse().col(h).cwiseProduct(Focals(s));
}

Eigen::Vector4d FocalCoords(const RigState& s, const RigState& relative_to) {
  const Eigen::Vector4d a = Focals(s), b = Focals(relative_to);
  Eigen::Vector4d u;
  for (int i = 0; i < 4; ++i) u[i] = std::log(a[i] / b[i]);
  return FocalCoordMatrix() * u;
}

}  // namespace stereocal::selfcal
