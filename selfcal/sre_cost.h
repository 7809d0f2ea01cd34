// Residuals of SRE self-calibration: templated on the scalar so doubles and ceres::Jets flow
// through the same code (values, autodiff Jacobians and first-order sigmas from pixel noise).
#pragma once

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <cmath>

#include "core/epipolar_plane.h"
#include "core/lens_models.h"
#include "selfcal/rig_state.h"

namespace stereocal::selfcal {

namespace detail {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// left_from_right rotation Ry(yaw) Rx(pitch) Rz(roll) (rig_state.h).
template <typename T>
Mat3<T> LeftFromRightRotation(const T* rpy) {
  using std::cos;
  using std::sin;
  const T cr = cos(rpy[kRoll]), sr = sin(rpy[kRoll]);
  const T cp = cos(rpy[kPitch]), sp = sin(rpy[kPitch]);
  const T cy = cos(rpy[kYaw]), sy = sin(rpy[kYaw]);
  Mat3<T> Ry, Rx, Rz;
  Ry << cy, T(0), sy, T(0), T(1), T(0), -sy, T(0), cy;
  Rx << T(1), T(0), T(0), T(0), cp, -sp, T(0), sp, cp;
  Rz << cr, -sr, T(0), sr, cr, T(0), T(0), T(0), T(1);
  return Ry * Rx * Rz;
}

// Right camera centre in the left frame, baseline length B held fixed.
template <typename T>
Vec3<T> RightCentreInLeft(const T* tyz, double length, double sign) {
  using std::sqrt;
  const T x2 = T(length * length) - tyz[kTy] * tyz[kTy] - tyz[kTz] * tyz[kTz];
  return Vec3<T>(T(sign) * sqrt(x2), tyz[kTy], tyz[kTz]);
}

// Unit ray of pixel q in its camera frame (undistortion through the model's Unproject, whose
// one Newton step in T carries the implicit derivative).
template <typename T>
bool UnitRayGeneric(LensModel lens, const T* intr, const T* q, Vec3<T>* ray) {
  T x, y;
  const bool ok =
      VisitLensModel(lens, [&](auto model) { return decltype(model)::Unproject(intr, q, &x, &y); });
  if (!ok) return false;
  Vec3<T> v(x, y, T(1));
  *ray = v / v.norm();
  return true;
}

template <typename T>
bool UnitRay(LensModel lens, const T* intr, const T* q, Vec3<T>* ray) {
  return UnitRayGeneric(lens, intr, q, ray);
}

// Jets sized exactly (speed): a ray depends on one camera's intrinsics and its pixel only, but the
// cost's Jets carry the derivatives of every parameter block (36 for OPENCV5 SRE). The
// undistortion (the costliest part of a residual) runs in a small Jet over (intrinsics, pixel)
// (kMaxIntrinsics + 2 derivatives) and the result is chained into the big Jet:
// d ray = sum_i d ray/d p_i d p_i.
template <int K>
bool UnitRay(LensModel lens, const ceres::Jet<double, K>* intr, const ceres::Jet<double, K>* q,
             Vec3<ceres::Jet<double, K>>* ray) {
  constexpr int kPixelU = kMaxIntrinsics, kPixelV = kMaxIntrinsics + 1;  // small Jet's slots
  constexpr int kSmall = kMaxIntrinsics + 2;
  if constexpr (K <= kSmall) {
    return UnitRayGeneric(lens, intr, q, ray);
  } else {
    using S = ceres::Jet<double, kSmall>;
    const int n = NumIntrinsics(lens);
    if (n > kMaxIntrinsics) return UnitRayGeneric(lens, intr, q, ray);
    S is[kMaxIntrinsics], qs[2];
    for (int i = 0; i < n; ++i) is[i] = S(intr[i].a, i);
    qs[0] = S(q[0].a, kPixelU);
    qs[1] = S(q[1].a, kPixelV);
    Vec3<S> rs;
    if (!UnitRayGeneric(lens, is, qs, &rs)) return false;
    for (int j = 0; j < 3; ++j) {
      ceres::Jet<double, K>& out = (*ray)[j];
      out.a = rs[j].a;
      out.v = rs[j].v[kPixelU] * q[0].v + rs[j].v[kPixelV] * q[1].v;
      for (int i = 0; i < n; ++i) out.v += rs[j].v[i] * intr[i].v;
    }
    return true;
  }
}

// The pixel the lens model sees for right pixel q under the vertical saddle warp[0] = c
// (rig_state.h RightWarpOffset; warp may be null: none): (u, v - c fy x y) with x, y the pixel's
// normalised coordinates (u - cx) / fx, (v - cy) / fy, as the simulator renders it.
template <typename T>
void RightModelPixel(const T* ir, const T* warp, const T* q, T* q_model) {
  q_model[0] = q[0];
  q_model[1] = q[1];
  if (!warp) return;
  const T x = (q[0] - ir[2]) / ir[0];
  const T y = (q[1] - ir[3]) / ir[1];
  q_model[1] -= warp[kVerticalSaddle] * ir[1] * x * y;
}

// The rotation Exp(angular_velocity dt).
template <typename T>
Mat3<T> TurnDuring(const Eigen::Vector3d& angular_velocity, const T& dt) {
  const T w[3] = {T(angular_velocity.x()) * dt, T(angular_velocity.y()) * dt,
                  T(angular_velocity.z()) * dt};
  Mat3<T> dR;
  ceres::AngleAxisToRotationMatrix(w, ceres::ColumnMajorAdapter3x3(dR.data()));
  return dR;
}

// The pose of an epoch dt seconds later, to first order in its motion (EpochPose): the rotation
// Exp(omega dt) R_nl, the centre C_l + v dt.
template <typename T>
void ShiftInTime(const EpochPose& pose, const T& dt, Mat3<T>* R_nl, Vec3<T>* C_l) {
  *R_nl = TurnDuring(pose.angular_velocity, dt) * *R_nl;
  *C_l += pose.velocity.cast<T>() * dt;
}

// Ray direction and centre in the navigation frame, with the epoch's navigation correction
// corr = (omega, delta) (rotation vector in the nav frame, position offset, may be null) and the
// time offsets timing = (nav_dt, right_dt) (rig_state.h; may be null: none) and the right image's
// warp (RightModelPixel; may be null):
//   R_nl, C_l = the navigation's pose dt later (ShiftInTime), dt = nav_dt (+ right_dt, right)
//   R_nl' = Exp(omega) R_nl,  C_l' = C_l + delta
//   left:  v = R_nl' ray,            C = C_l'
//   right: v = R_nl' R_lr ray,       C = C_l' + R_nl' c_r
template <typename T>
bool RayInNav(LensModel lens, const T* il, const T* ir, const Mat3<T>& R_lr, const Vec3<T>& c_r,
              const ObsGeometry& o, const T* q, const T* corr, const T* timing, const T* warp,
              Vec3<T>* v, Vec3<T>* C) {
  Vec3<T> ray;
  T q_model[2];
  RightModelPixel(ir, o.camera == 0 ? static_cast<const T*>(nullptr) : warp, q, q_model);
  if (!UnitRay(lens, o.camera == 0 ? il : ir, q_model, &ray)) return false;
  Mat3<T> R_nl = o.pose.nav_from_left_rot.cast<T>();
  Vec3<T> C_l = o.pose.left_in_nav.cast<T>();
  if (timing) ShiftInTime(o.pose, o.camera == 0 ? timing[0] : timing[0] + timing[1], &R_nl, &C_l);
  if (corr) {
    Mat3<T> dR;
    ceres::AngleAxisToRotationMatrix(corr, ceres::ColumnMajorAdapter3x3(dR.data()));
    R_nl = dR * R_nl;
    C_l += Vec3<T>(corr[3], corr[4], corr[5]);
  }
  if (o.camera == 0) {
    *v = R_nl * ray;
    *C = C_l;
  } else {
    *v = R_nl * (R_lr * ray);
    *C = C_l + R_nl * c_r;
  }
  return true;
}

// Range along ray b to the landmark, triangulated inside the epipolar plane of the pair: with
// d = C_a - C_b and the plane normal m = d x v_b, ray a is first projected into the plane,
// v_a' = v_a - (v_a . m) m / |m|^2, then C_b + lambda v_b = C_a + mu v_a' gives
//   lambda = ((d x v_a') . (v_b x v_a')) / |v_b x v_a'|^2
// For intersecting rays this equals the closest-point range of docs/selfcal.md
// (lambda = (d . n) / (v_b . n), n = v_a x (v_a x v_b)). Off-plane pixel noise, however, enters the
// closest-point range to first order (through the skew of the rays) and biases the focal lengths
// and the relative yaw (a 2 % fy bias at 0.3 px noise in the synthetic test); in-plane it enters
// only to second order. The off-plane part is the coplanarity residual's job.
template <typename T>
T RangeAlongB(const Vec3<T>& Ca, const Vec3<T>& va, const Vec3<T>& Cb, const Vec3<T>& vb) {
  const Vec3<T> d = Ca - Cb;
  const Vec3<T> m = d.cross(vb);
  const Vec3<T> va_in = va - m * (va.dot(m) / m.squaredNorm());
  const Vec3<T> s = vb.cross(va_in);
  return d.cross(va_in).dot(s) / s.squaredNorm();
}

}  // namespace detail

// The scale restraint of a triplet (a, b, c) with b the common image, (a, b) the stereo pair and
// (c, b) the temporal pair: both pairs must put the landmark at the same range along ray b,
//   r = log(lambda_ab / lambda_cb)     (dimensionless, ~ relative range difference)
// where lambda_xb is the range along ray b triangulated with ray x (in their epipolar plane).
// Why the log ratio and not lambda_ab - lambda_cb (docs/selfcal.md): triangulated ranges scale
// with the focal length (lambda ~ B f / disparity), so the noise of a range difference does too
// and, with weights held fixed in a solve, the solver lowers its cost by shrinking f (the
// "-0.1 % common focal-length bias" of the feasibility study; -0.2 % in our synthetic test). The
// ratio is invariant to that scale, so a fixed weight stays right. Zero at truth either way.
// `dc` (3 values, may be null) perturbs C_c: it carries the navigation's relative-motion error
// into the sigma. Returns false outside the lens model's domain or when a range is not positive;
// lambda_ab and lambda_cb are returned in range[0..1] (if non-null).
// corr_ab, corr_c: navigation corrections (6 each, may be null) of the stereo pair's epoch and of
// the temporal partner's epoch; timing: the time offsets (2, may be null); warp: the right
// image's vertical saddle (1, may be null).
template <typename T>
bool SreResidual(LensModel lens, const T* il, const T* ir, const T* rot, const T* tyz,
                 double length, double sign, const ObsGeometry* obs /*a,b,c*/, const T* q /*6*/,
                 const T* dc, const T* corr_ab, const T* corr_c, const T* timing, const T* warp,
                 T* r, T* range = nullptr) {
  using namespace detail;
  using std::log;
  const Mat3<T> R_lr = LeftFromRightRotation(rot);
  const Vec3<T> c_r = RightCentreInLeft(tyz, length, sign);
  Vec3<T> v[3], C[3];
  for (int i = 0; i < 3; ++i)
    if (!RayInNav(lens, il, ir, R_lr, c_r, obs[i], q + 2 * i, i < 2 ? corr_ab : corr_c, timing,
                  warp, &v[i], &C[i]))
      return false;
  if (dc) C[2] += Vec3<T>(dc[0], dc[1], dc[2]);
  const T lab = RangeAlongB(C[0], v[0], C[1], v[1]);
  const T lcb = RangeAlongB(C[2], v[2], C[1], v[1]);
  if (range) {
    range[0] = lab;
    range[1] = lcb;
  }
  if (!(lab > T(0) && lcb > T(0))) return false;
  *r = log(lab / lcb);
  return true;
}

// Coplanarity (epipolar) condition of a stereo match, in the left camera frame, scaled to pixels:
//   r = c_r . (v_l x R_lr v_r) * f / B,   f = (fy_left + fy_right) / 2,  v unit rays
// which is, to first order, the vertical disparity in pixels. Scale restraints alone barely see
// a rotation about the baseline; this does (docs/selfcal.md). The factor f/B matters for the same
// reason as the log ratio above: an angular residual with a fixed weight lets the solver inflate
// fy to shrink the noise (a 2 % fy bias at 0.3 px in the synthetic test); in pixels it cannot.
// With a right camera delay right_dt (timing[1]; timing may be null) the right image shows the
// rig moved by the epoch's motion (`motion`: the left camera's velocity and angular velocity in
// the left frame): R_lr' = Exp(w dt) R_lr, c_r' = v dt + Exp(w dt) c_r. The navigation clock
// offset does not enter (both cameras shift together). The right pixel goes through the saddle
// warp (RightModelPixel; warp may be null).
struct LeftFrameMotion {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s
  static LeftFrameMotion Of(const EpochPose& pose) {
    return {pose.nav_from_left_rot.transpose() * pose.velocity,
            pose.nav_from_left_rot.transpose() * pose.angular_velocity};
  }
};
template <typename T>
bool CoplanarityResidual(LensModel lens, const T* il, const T* ir, const T* rot, const T* tyz,
                         double length, double sign, const T* q /*ql, qr*/, const T* timing,
                         const T* warp, const LeftFrameMotion& motion, T* r) {
  using namespace detail;
  Mat3<T> R_lr = LeftFromRightRotation(rot);
  Vec3<T> c_r = RightCentreInLeft(tyz, length, sign);
  if (timing) {
    const T dt = timing[1];
    const Mat3<T> dR = TurnDuring(motion.angular_velocity, dt);
    R_lr = dR * R_lr;
    c_r = motion.velocity.cast<T>() * dt + dR * c_r;
  }
  Vec3<T> vl, vr;
  T qr_model[2];
  RightModelPixel(ir, warp, q + 2, qr_model);
  if (!UnitRay(lens, il, q, &vl) || !UnitRay(lens, ir, qr_model, &vr)) return false;
  *r = OffPlaneTripleProduct<T>(c_r, vl, R_lr * vr) * (T(0.5) * (il[1] + ir[1]) / T(length));
  return true;
}

// Whitened scale restraint: residual = log(lambda_ab / lambda_cb) / sigma, sigma fixed at
// construction (first-order, from pixel and motion noise at the estimate of that solve).
// M: the lens model's struct (core/lens_models.h).
template <typename M>
struct SreCost {
  SreCost(const ObsGeometry (&o)[3], double inv_sigma_in, double length_in, double sign_in)
      : obs{o[0], o[1], o[2]}, inv_sigma(inv_sigma_in), length(length_in), sign(sign_in) {}
  template <typename T>
  bool operator()(const T* il, const T* ir, const T* rot, const T* tyz, const T* timing,
                  const T* warp, const T* corr_ab, const T* corr_c, T* residual) const {
    T q[6];
    for (int i = 0; i < 3; ++i) {
      q[2 * i] = T(obs[i].q.x());
      q[2 * i + 1] = T(obs[i].q.y());
    }
    T r;
    if (!SreResidual(M::kModel, il, ir, rot, tyz, length, sign, obs, q,
                     static_cast<const T*>(nullptr), corr_ab, corr_c, timing, warp, &r))
      return false;
    residual[0] = r * inv_sigma;
    return true;
  }
  ObsGeometry obs[3];
  double inv_sigma, length, sign;
};

// Whitened coplanarity: residual = c_r . (v_l x R_lr v_r) f / B / sigma.
template <typename M>
struct CoplanarityCost {
  CoplanarityCost(const Eigen::Vector2d& ql_in, const Eigen::Vector2d& qr_in,
                  const LeftFrameMotion& motion_in, double inv_sigma_in, double length_in,
                  double sign_in)
      : ql(ql_in),
        qr(qr_in),
        motion(motion_in),
        inv_sigma(inv_sigma_in),
        length(length_in),
        sign(sign_in) {}
  template <typename T>
  bool operator()(const T* il, const T* ir, const T* rot, const T* tyz, const T* timing,
                  const T* warp, T* residual) const {
    const T q[4] = {T(ql.x()), T(ql.y()), T(qr.x()), T(qr.y())};
    T r;
    if (!CoplanarityResidual(M::kModel, il, ir, rot, tyz, length, sign, q, timing, warp, motion,
                             &r))
      return false;
    residual[0] = r * inv_sigma;
    return true;
  }
  Eigen::Vector2d ql, qr;
  LeftFrameMotion motion;
  double inv_sigma, length, sign;
};

// Gaussian prior on some coordinates of one parameter block, quadratic (never under a robust
// loss: docs/selfcal.md):  residual_j = (x[index_j] - mean_j) / sigma_j.
class PriorCost : public ceres::CostFunction {
 public:
  PriorCost(int block_size, std::vector<int> index, std::vector<double> mean,
            std::vector<double> sigma)
      : index_(std::move(index)), mean_(std::move(mean)), sigma_(std::move(sigma)) {
    set_num_residuals(static_cast<int>(index_.size()));
    mutable_parameter_block_sizes()->push_back(block_size);
    block_size_ = block_size;
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    for (size_t j = 0; j < index_.size(); ++j)
      residuals[j] = (x[0][index_[j]] - mean_[j]) / sigma_[j];
    if (jacobians && jacobians[0]) {
      std::fill(jacobians[0], jacobians[0] + index_.size() * block_size_, 0.0);
      for (size_t j = 0; j < index_.size(); ++j)
        jacobians[0][j * block_size_ + index_[j]] = 1.0 / sigma_[j];
    }
    return true;
  }

 private:
  std::vector<int> index_;
  std::vector<double> mean_, sigma_;
  int block_size_ = 0;
};

// First-order standard deviations of the raw residuals: derivatives with respect to the pixels
// (and the temporal partner's position) by Jets, at the given state.
//   sigma^2 = sigma_px^2 |dr/dq|^2 + sigma_motion^2 |dr/dC_c|^2
// Returns false outside the domain; range[0..1] get lambda_ab, lambda_cb.
// corr_ab, corr_c: navigation corrections (6 each) or null.
bool SreSigma(const RigState& s, const ObsGeometry (&obs)[3], double pixel_sigma,
              double motion_sigma, const double* corr_ab, const double* corr_c, double* r,
              double* sigma, double* range);
// Epipolar consistency of a triplet's two pairs: the distance of ray a (stereo partner) and of
// ray c (temporal partner) from their epipolar planes with ray b, as angles times the mean fy
// (pixels), at the given state and navigation corrections. The scale restraint itself
// triangulates inside the epipolar plane and so does not see an observation that is off it (a
// wrong match far from the epipolar line can still give a plausible range ratio): the solver
// gates triplets on these. Returns false outside the domain.
bool TripletEpipolarPx(const RigState& s, const ObsGeometry (&obs)[3], const double* corr_ab,
                       const double* corr_c, double* ab_px, double* cb_px);
bool CoplanaritySigma(const RigState& s, const Eigen::Vector2d& ql, const Eigen::Vector2d& qr,
                      const LeftFrameMotion& motion, double pixel_sigma, double* r, double* sigma);

// Cost functions for the state's lens model (VisitLensModel, core/lens_models.h).
// SRE parameter blocks: left, right intrinsics, rotation, baseline direction, time offsets (2),
// right image warp (1), nav correction of the stereo epoch, of the temporal epoch (6 each).
// Coplanarity: the first six.
ceres::CostFunction* MakeSreCost(const RigState& s, const ObsGeometry (&obs)[3], double inv_sigma);
ceres::CostFunction* MakeCoplanarityCost(const RigState& s, const Eigen::Vector2d& ql,
                                         const Eigen::Vector2d& qr, const LeftFrameMotion& motion,
                                         double inv_sigma);

}  // namespace stereocal::selfcal
