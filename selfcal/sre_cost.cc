// GCC 12 flags core's lens::UndistortNormalized (a fixed-size array filled for the first
// num_intrinsics entries) as maybe-uninitialized when instantiated with Jets at -O3; it is not
// (num_intrinsics >= 4 always). Silenced here rather than editing the core header.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "selfcal/sre_cost.h"

namespace stereocal::selfcal {

namespace {
// The autodiff cost of functor F for the state's lens model: its block sizes are the model's
// parameter count.
template <template <typename> class F, int... Extra, typename... Args>
ceres::CostFunction* MakeCost(LensModel lens, Args&&... args) {
  return VisitLensModel(lens, [&](auto model) -> ceres::CostFunction* {
    using M = decltype(model);
    constexpr int n = M::kNumParams;
    return new ceres::AutoDiffCostFunction<F<M>, 1, n, n, 3, 2, 2, 1, Extra...>(new F<M>(args...));
  });
}
}  // namespace

ceres::CostFunction* MakeSreCost(const RigState& s, const ObsGeometry (&obs)[3], double inv_sigma) {
  return MakeCost<SreCost, 6, 6>(s.lens, obs, inv_sigma, s.baseline_length, s.baseline_sign);
}

ceres::CostFunction* MakeCoplanarityCost(const RigState& s, const Eigen::Vector2d& ql,
                                         const Eigen::Vector2d& qr, const LeftFrameMotion& motion,
                                         double inv_sigma) {
  return MakeCost<CoplanarityCost>(s.lens, ql, qr, motion, inv_sigma, s.baseline_length,
                                   s.baseline_sign);
}

bool SreSigma(const RigState& s, const ObsGeometry (&obs)[3], double pixel_sigma,
              double motion_sigma, const double* corr_ab, const double* corr_c, double* r,
              double* sigma, double* range) {
  using J = ceres::Jet<double, 9>;
  const int n = s.num_intrinsics();
  J il[kMaxIntrinsics], ir[kMaxIntrinsics], rot[3], tyz[2], q[6], dc[3];
  for (int i = 0; i < n; ++i) {
    il[i] = J(s.left[i]);
    ir[i] = J(s.right[i]);
  }
  for (int i = 0; i < 3; ++i) rot[i] = J(s.rotation[i]);
  for (int i = 0; i < 2; ++i) tyz[i] = J(s.baseline_dir[i]);
  for (int i = 0; i < 3; ++i) {
    q[2 * i] = J(obs[i].q.x(), 2 * i);
    q[2 * i + 1] = J(obs[i].q.y(), 2 * i + 1);
    dc[i] = J(0.0, 6 + i);
  }
  J cab[6], cc[6];
  for (int i = 0; i < 6; ++i) {
    cab[i] = J(corr_ab ? corr_ab[i] : 0.0);
    cc[i] = J(corr_c ? corr_c[i] : 0.0);
  }
  const J timing[2] = {J(s.timing[0]), J(s.timing[1])};
  const J warp[1] = {J(s.right_warp[0])};
  J rj, lab[2];
  if (!SreResidual(s.lens, il, ir, rot, tyz, s.baseline_length, s.baseline_sign, obs, q, dc, cab,
                   cc, timing, warp, &rj, lab))
    return false;
  double var = 0;
  for (int i = 0; i < 6; ++i) var += pixel_sigma * pixel_sigma * rj.v[i] * rj.v[i];
  for (int i = 6; i < 9; ++i) var += motion_sigma * motion_sigma * rj.v[i] * rj.v[i];
  *r = rj.a;
  *sigma = std::sqrt(var);
  if (range) {
    range[0] = lab[0].a;
    range[1] = lab[1].a;
  }
  return std::isfinite(*r) && std::isfinite(*sigma) && *sigma > 0;
}

bool TripletEpipolarPx(const RigState& s, const ObsGeometry (&obs)[3], const double* corr_ab,
                       const double* corr_c, double* ab_px, double* cb_px) {
  using namespace detail;
  const Mat3<double> R_lr = LeftFromRightRotation(s.rotation);
  const Vec3<double> c_r = RightCentreInLeft(s.baseline_dir, s.baseline_length, s.baseline_sign);
  Vec3<double> v[3], C[3];
  for (int i = 0; i < 3; ++i) {
    const double q[2] = {obs[i].q.x(), obs[i].q.y()};
    if (!RayInNav(s.lens, s.left.data(), s.right.data(), R_lr, c_r, obs[i], q,
                  i < 2 ? corr_ab : corr_c, s.timing, s.right_warp, &v[i], &C[i]))
      return false;
  }
  const double f = 0.5 * (s.left[1] + s.right[1]);
  auto off_plane_px = [&](int x) {
    return std::abs(OffPlaneAngle<double>(C[x] - C[1], v[1], v[x].normalized())) * f;
  };
  *ab_px = off_plane_px(0);
  *cb_px = off_plane_px(2);
  return std::isfinite(*ab_px) && std::isfinite(*cb_px);
}

bool CoplanaritySigma(const RigState& s, const Eigen::Vector2d& ql, const Eigen::Vector2d& qr,
                      const LeftFrameMotion& motion, double pixel_sigma, double* r, double* sigma) {
  using J = ceres::Jet<double, 4>;
  const int n = s.num_intrinsics();
  J il[kMaxIntrinsics], ir[kMaxIntrinsics], rot[3], tyz[2];
  for (int i = 0; i < n; ++i) {
    il[i] = J(s.left[i]);
    ir[i] = J(s.right[i]);
  }
  for (int i = 0; i < 3; ++i) rot[i] = J(s.rotation[i]);
  for (int i = 0; i < 2; ++i) tyz[i] = J(s.baseline_dir[i]);
  const J q[4] = {J(ql.x(), 0), J(ql.y(), 1), J(qr.x(), 2), J(qr.y(), 3)};
  const J timing[2] = {J(s.timing[0]), J(s.timing[1])};
  const J warp[1] = {J(s.right_warp[0])};
  J rj;
  if (!CoplanarityResidual(s.lens, il, ir, rot, tyz, s.baseline_length, s.baseline_sign, q, timing,
                           warp, motion, &rj))
    return false;
  *r = rj.a;
  *sigma = pixel_sigma * rj.v.norm();
  return std::isfinite(*r) && std::isfinite(*sigma) && *sigma > 0;
}

}  // namespace stereocal::selfcal
