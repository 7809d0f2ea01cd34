// Distance of a ray from an epipolar plane: the plane through both camera centres that contains
// the other camera's ray of the same point. Zero for a perfect match; to first order the vertical
// disparity after rectification. Templated on the scalar so doubles and ceres::Jets (autodiff,
// first-order sigmas) share the one definition. Every self-calibration residual, gate and test of
// "off the epipolar plane" goes through here; each caller multiplies the angle by its own pixel
// scale (radians -> pixels), which it names.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace stereocal {

// Angle (radians, signed by the normal n = baseline x ray_in_plane) of `unit_ray` off the plane
// spanned by `baseline` (between the two camera centres, any length) and `ray_in_plane` (the
// other camera's ray), all in one frame: asin(n / |n| . unit_ray). NaN when the baseline and
// ray_in_plane are parallel (no plane); the sine is clamped to [-1, 1] against rounding.
template <typename T>
T OffPlaneAngle(const Eigen::Matrix<T, 3, 1>& baseline, const Eigen::Matrix<T, 3, 1>& ray_in_plane,
                const Eigen::Matrix<T, 3, 1>& unit_ray) {
  using std::asin;
  const Eigen::Matrix<T, 3, 1> n = baseline.cross(ray_in_plane);
  const T sine = (n / n.norm()).dot(unit_ray);
  return asin(std::clamp(sine, T(-1), T(1)));
}

// The same distance in its first-order, unnormalised form, the scalar triple product
//   baseline . (ray_in_plane x unit_ray) = |baseline| sin(angle(baseline, ray_in_plane))
//   sin(off-plane angle)
// for unit rays: the off-plane angle weighted by how far the ray is from the baseline direction.
// SRE's coplanarity residual is this over |baseline| (selfcal/sre_cost.h); with the weight the
// residual has no asin and no normalisation in its derivative, and it is what SRE's solutions
// were tuned with (docs/selfcal.md "Residuals").
template <typename T>
T OffPlaneTripleProduct(const Eigen::Matrix<T, 3, 1>& baseline,
                        const Eigen::Matrix<T, 3, 1>& ray_in_plane,
                        const Eigen::Matrix<T, 3, 1>& unit_ray) {
  return baseline.dot(ray_in_plane.cross(unit_ray));
}

}  // namespace stereocal
