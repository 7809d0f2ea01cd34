// Residual of the epipolar (navigation-free) self-calibration: the coplanarity of one stereo
// match, in pixels. Templated on the scalar so doubles and ceres::Jets share the code.
//
// State (one parameter block of kEpipolarStateSize): the right camera's rotation relative to the
// left one (roll pitch yaw, radians, as in rig_state.h: left_from_right = Ry(yaw) Rx(pitch)
// Rz(roll)), the right/left focal ratio right.fy / left.fy (right.fx follows with its initial
// fx/fy aspect), and the right principal point (px). Everything else (the left camera, the right
// distortion, the baseline direction and length) is held at the initial calibration: stereo
// matches alone cannot see the common focal scale or the baseline length (docs/epipolar.md).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "core/epipolar_plane.h"
#include "selfcal/sre_cost.h"

namespace stereocal::selfcal {

enum EpipolarOffset : int {
  kEpiRoll = 0,
  kEpiPitch = 1,
  kEpiYaw = 2,
  kEpiFocalRatio = 3,
  kEpiRightCx = 4,
  kEpiRightCy = 5
};
constexpr int kEpipolarStateSize = 6;

// What the residual holds fixed, from the initial calibration.
struct EpipolarFixed {
  std::vector<double> left;     // left intrinsics (mrcal order)
  std::vector<double> right;    // initial right intrinsics (distortion and fx/fy are used)
  double tyz[2] = {0, 0};       // baseline direction (rig_state.h)
  double length = 0, sign = 1;  // baseline length (m) and sign of its x component
  double px_per_rad() const { return left[1]; }  // the fixed pixel scale: left fy
};

// Coplanarity of a stereo match: the angle of the right camera's ray off the epipolar plane
// spanned by the baseline and the left camera's ray, times the left fy (pixels; to first order
// the vertical disparity after rectification). The same definition as the acceptance test's
// held-out residual (acceptance.h), so what the solve lowers is what the test measures. The
// scale is the fixed left fy, not a focal length being estimated: a scale that moved with the
// estimate would let the solver lower the cost by shrinking it.
//   n = c_r x v_l (left frame), r = asin(n/|n| . R_lr v_r) * fy_left
// `vl` is the left unit ray (fixed: the left camera is not estimated). M: the lens model's struct
// (core/lens_models.h).
template <typename M, typename T>
bool EpipolarResidual(const EpipolarFixed& fx, const Eigen::Vector3d& vl, const double* qr,
                      const T* x, T* r) {
  using namespace detail;
  T ir[M::kNumParams];
  for (int i = 0; i < M::kNumParams; ++i) ir[i] = T(fx.right[i]);
  ir[1] = T(fx.left[1]) * x[kEpiFocalRatio];
  ir[0] = T(fx.right[0] / fx.right[1]) * ir[1];
  ir[2] = x[kEpiRightCx];
  ir[3] = x[kEpiRightCy];
  const T q[2] = {T(qr[0]), T(qr[1])};
  Vec3<T> vr;
  if (!UnitRay(M::kModel, ir, q, &vr)) return false;
  const Mat3<T> R_lr = LeftFromRightRotation(x);  // x[0..2] = roll pitch yaw
  const T tyz[2] = {T(fx.tyz[0]), T(fx.tyz[1])};
  const Vec3<T> c_r = RightCentreInLeft(tyz, fx.length, fx.sign);
  *r = OffPlaneAngle<T>(c_r, vl.cast<T>(), R_lr * vr) * T(fx.px_per_rad());
  return true;
}

// Whitened cost: residual / sigma (sigma in pixels, fixed for the solve).
template <typename M>
struct EpipolarCost {
  EpipolarCost(const EpipolarFixed& f, const Eigen::Vector3d& vl_in, const Eigen::Vector2d& qr_in,
               double inv_sigma_in)
      : fixed(f), vl(vl_in), qr{qr_in.x(), qr_in.y()}, inv_sigma(inv_sigma_in) {}
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    T r;
    if (!EpipolarResidual<M>(fixed, vl, qr, x, &r)) return false;
    residual[0] = r * inv_sigma;
    return true;
  }
  EpipolarFixed fixed;
  Eigen::Vector3d vl;
  double qr[2];
  double inv_sigma;
};

// Autodiff cost for the cameras' lens model (VisitLensModel on left.lens; the right camera has the
// same model); null when the left pixel cannot be unprojected.
ceres::CostFunction* MakeEpipolarCost(const EpipolarFixed& fixed, const CameraModel& left,
                                      const Eigen::Vector2d& ql, const Eigen::Vector2d& qr,
                                      double inv_sigma);
// The raw residual (px) at state x; false outside the lens model's domain.
bool EpipolarResidualPx(const EpipolarFixed& fixed, const CameraModel& left,
                        const Eigen::Vector2d& ql, const Eigen::Vector2d& qr, const double* x,
                        double* r);

}  // namespace stereocal::selfcal
