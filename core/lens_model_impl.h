// Template bodies of lens_model.h.
#pragma once

namespace stereocal {
namespace lens {

namespace detail {
// Jacobian of Distort with respect to (x, y) by central differences would lose digits; the
// analytic 2x2 below is what Newton needs, evaluated in double.
inline bool DistortWithJacobian(int n_dist, const double* d, double x, double y, double* xd,
                                double* yd, double J[4]) {
  if (n_dist == 0) {
    *xd = x;
    *yd = y;
    J[0] = 1;
    J[1] = 0;
    J[2] = 0;
    J[3] = 1;
    return true;
  }
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3];
  const double k3 = n_dist >= 5 ? d[4] : 0.0;
  const double k4 = n_dist >= 8 ? d[5] : 0.0, k5 = n_dist >= 8 ? d[6] : 0.0,
               k6 = n_dist >= 8 ? d[7] : 0.0;
  const double num = 1 + k1 * r2 + k2 * r4 + k3 * r6;
  const double den = 1 + k4 * r2 + k5 * r4 + k6 * r6;
  if (!(den > 0)) return false;
  const double dnum = k1 + 2 * k2 * r2 + 3 * k3 * r4;  // d num / d r2
  const double dden = k4 + 2 * k5 * r2 + 3 * k6 * r4;
  const double radial = num / den;
  const double drad = (dnum * den - num * dden) / (den * den);  // d radial / d r2
  *xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  *yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  // d r2/dx = 2x, d r2/dy = 2y
  J[0] = radial + x * drad * 2 * x + 2 * p1 * y + p2 * 6 * x;  // dxd/dx
  J[1] = x * drad * 2 * y + 2 * p1 * x + p2 * 2 * y;           // dxd/dy
  J[2] = y * drad * 2 * x + p1 * 2 * x + 2 * p2 * y;           // dyd/dx
  J[3] = radial + y * drad * 2 * y + p1 * 6 * y + 2 * p2 * x;  // dyd/dy
  return true;
}

// Newton in double: find (x, y) with Distort(x, y) = (mx, my). Stops when the step is at the
// rounding level, then accepts only a true root inside the valid domain (positive Jacobian
// determinant, residual at the rounding level): beyond the fold of the radial curve Newton can land
// on a spurious root or wander, and that must read as "outside the domain", not as a ray.
// Inside the domain Newton converges quadratically in a handful of steps; the cap only bounds the
// wandering beyond the fold, whose end point the root check below rejects anyway.
constexpr int kMaxNewtonIterations = 60;

inline bool UndistortNewton(int n_dist, const double* d, double mx, double my, double* x,
                            double* y) {
  double px = mx, py = my;
  for (int it = 0; it < kMaxNewtonIterations; ++it) {
    double xd = 0, yd = 0, J[4] = {1, 0, 0, 1};
    if (!DistortWithJacobian(n_dist, d, px, py, &xd, &yd, J)) return false;
    const double ex = xd - mx, ey = yd - my;
    const double det = J[0] * J[3] - J[1] * J[2];
    if (!(det > 1e-12)) return false;  // fold of the distortion map: outside the valid domain
    const double sx = (J[3] * ex - J[1] * ey) / det;
    const double sy = (-J[2] * ex + J[0] * ey) / det;
    px -= sx;
    py -= sy;
    if (!std::isfinite(px) || !std::isfinite(py)) return false;
    if (std::abs(sx) + std::abs(sy) < 1e-15 * (1 + std::abs(px) + std::abs(py))) break;
  }
  double xd = 0, yd = 0, J[4] = {0, 0, 0, 0};
  if (!DistortWithJacobian(n_dist, d, px, py, &xd, &yd, J)) return false;
  if (!(J[0] * J[3] - J[1] * J[2] > 1e-12)) return false;
  if (!(std::abs(xd - mx) + std::abs(yd - my) < 1e-12 * (1 + std::abs(mx) + std::abs(my)))) {
    return false;
  }
  *x = px;
  *y = py;
  return true;
}
}  // namespace detail

template <typename T>
bool UndistortNormalized(int num_intrinsics, const T* params, const T* q, T* x_out, T* y_out) {
  const int n_dist = NumDistortion(num_intrinsics);
  double pd[kMaxIntrinsics] = {};
  for (int i = 0; i < num_intrinsics; ++i) pd[i] = ValueOf(params[i]);
  if (!(pd[0] != 0.0 && pd[1] != 0.0)) return false;
  const double mx = (ValueOf(q[0]) - pd[2]) / pd[0];
  const double my = (ValueOf(q[1]) - pd[3]) / pd[1];
  double x0, y0;
  if (!detail::UndistortNewton(n_dist, pd + 4, mx, my, &x0, &y0)) return false;
  // One Newton step in T at the solution: value unchanged (residual ~0), derivatives exact.
  const T mxT = (q[0] - params[2]) / params[0];
  const T myT = (q[1] - params[3]) / params[1];
  T xd, yd;
  const T xT(x0), yT(y0);
  if (!Distort(n_dist, params + 4, xT, yT, &xd, &yd)) return false;
  double xdv = 0, ydv = 0, J[4] = {1, 0, 0, 1};
  detail::DistortWithJacobian(n_dist, pd + 4, x0, y0, &xdv, &ydv, J);
  const double det = J[0] * J[3] - J[1] * J[2];
  const T ex = xd - mxT, ey = yd - myT;
  *x_out = xT - (J[3] * ex - J[1] * ey) / det;
  *y_out = yT - (-J[2] * ex + J[0] * ey) / det;
  return true;
}

}  // namespace lens
}  // namespace stereocal
