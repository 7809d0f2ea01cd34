// Lens models of the mrcal/OpenCV family, in mrcal's parameter order, so files interoperate with
// mrcal and OpenCV unchanged.
//
//   LENSMODEL_PINHOLE  fx fy cx cy
//   LENSMODEL_OPENCV4  fx fy cx cy k1 k2 p1 p2
//   LENSMODEL_OPENCV5  fx fy cx cy k1 k2 p1 p2 k3
//   LENSMODEL_OPENCV8  fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6
//
// Projection (OpenCV's cv::projectPoints, mrcal's mrcal_project; both put pixel centres at integer
// coordinates):
//   x = X/Z, y = Y/Z, r2 = x^2 + y^2
//   radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
//   xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx xd + cx,  v = fy yd + cy
//
// Valid domain: Z > 0 and a positive radial denominator. Unprojection inverts the distortion by
// Newton's method; it is valid where the distortion map is locally invertible and Newton started
// at the distorted point converges, i.e. inside the radius where d(r * radial(r))/dr > 0 (the
// monotonic part of the radial curve). Outside it Unproject returns false. Real lenses are only
// calibrated inside the imager, which for sane fits lies well inside that radius.
//
// Reference: OpenCV calib3d "Camera Calibration and 3D Reconstruction"; mrcal doc/lensmodels.org.
#pragma once

#include <cmath>
#include <optional>
#include <string>

namespace stereocal {

enum class LensModel { kPinhole, kOpenCV4, kOpenCV5, kOpenCV8 };

constexpr int kMaxIntrinsics = 12;

int NumIntrinsics(LensModel model);
// "LENSMODEL_OPENCV5" etc. (mrcal's names).
std::string LensModelName(LensModel model);
// Accepts mrcal's names and the short forms "OPENCV5", "opencv5", "pinhole".
std::optional<LensModel> LensModelFromName(const std::string& name);
// The model that holds `n` OpenCV distortion coefficients (SupportedDistortionCounts); nullopt
// for others.
std::optional<LensModel> LensModelForDistortionCount(int n);

namespace lens {

// Distortion of normalised coordinates (x, y) -> (xd, yd). `n_dist` is the number of distortion
// coefficients in d[] (0, 4, 5 or 8). Returns false outside the valid domain (radial denominator
// not positive). Templated so Ceres Jets flow through it.
template <typename T>
bool Distort(int n_dist, const T* d, const T& x, const T& y, T* xd, T* yd) {
  if (n_dist == 0) {
    *xd = x;
    *yd = y;
    return true;
  }
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  const T r6 = r4 * r2;
  const T k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3];
  T num = T(1.0) + k1 * r2 + k2 * r4;
  T den = T(1.0);
  if (n_dist >= 5) num += d[4] * r6;
  if (n_dist >= 8) den += d[5] * r2 + d[6] * r4 + d[7] * r6;
  if (!(den > T(0.0))) return false;
  const T radial = num / den;
  const T xy = x * y;
  *xd = x * radial + T(2.0) * p1 * xy + p2 * (r2 + T(2.0) * x * x);
  *yd = y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * xy;
  return true;
}

inline int NumDistortion(int num_intrinsics) { return num_intrinsics - 4; }

// Camera point -> pixel. params: fx fy cx cy [distortion...], `num_intrinsics` of them.
template <typename T>
bool Project(int num_intrinsics, const T* params, const T* p_cam, T* q) {
  if (!(p_cam[2] > T(0.0))) return false;
  const T x = p_cam[0] / p_cam[2];
  const T y = p_cam[1] / p_cam[2];
  T xd, yd;
  if (!Distort(NumDistortion(num_intrinsics), params + 4, x, y, &xd, &yd)) return false;
  q[0] = params[0] * xd + params[2];
  q[1] = params[1] * yd + params[3];
  return true;
}

// Value part of a double or a ceres::Jet, without including Ceres here.
inline double ValueOf(double v) { return v; }
template <typename J>
double ValueOf(const J& jet) {
  return jet.a;
}

// Pixel -> normalised coordinates (x, y) with (x, y, 1) the ray. Newton's method on the forward
// model, run on the values in double; then, for Jets, one Newton step in T at the converged
// point, which carries the implicit-function derivative
//   d(x,y)/dtheta = -(dD/d(x,y))^-1 (dD/dtheta - d(target)/dtheta)
// exactly to first order (docs/selfcal.md: differentiable undistortion).
template <typename T>
bool UndistortNormalized(int num_intrinsics, const T* params, const T* q, T* x_out, T* y_out);

}  // namespace lens
}  // namespace stereocal

#include "core/lens_model_impl.h"
