#include "core/camera_model.h"

#include <ceres/jet.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/lens_models.h"

namespace stereocal {

CameraModel::CameraModel(LensModel l, std::vector<double> p, int w, int h)
    : lens(l), intrinsics(std::move(p)), width(w), height(h) {
  Check();
}

void CameraModel::Check() const {
  const int n = NumIntrinsics(lens);
  if (static_cast<int>(intrinsics.size()) != n) {
    std::ostringstream s;
    s << LensModelName(lens) << " needs " << n << " intrinsics, got " << intrinsics.size();
    throw std::invalid_argument(s.str());
  }
  for (size_t i = 0; i < intrinsics.size(); ++i) {
    if (!std::isfinite(intrinsics[i])) {
      throw std::invalid_argument(std::string("intrinsic ") +
                                  IntrinsicName(lens, static_cast<int>(i)) + " is not finite");
    }
  }
  if (!(intrinsics[0] > 0 && intrinsics[1] > 0)) {
    throw std::invalid_argument("focal lengths must be positive");
  }
  if (width <= 0 || height <= 0) {
    std::ostringstream s;
    s << "image size " << width << "x" << height << " is not positive";
    throw std::invalid_argument(s.str());
  }
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = fx();
  k(1, 1) = fy();
  k(0, 2) = cx();
  k(1, 2) = cy();
  return k;
}

std::vector<double> CameraModel::OpenCvDistortion(const std::string& what) const {
  const int n_opencv = OpenCVDistortionCount(lens);
  if (n_opencv < 0)
    throw InputError(what + ": OpenCV has no form of the lens model " + LensModelName(lens));
  std::vector<double> d = Distortion();
  d.resize(std::max<size_t>(4, static_cast<size_t>(n_opencv)), 0.0);
  return d;
}

namespace {
constexpr int kJetSize = 3 + kMaxIntrinsics;
using Jet = ceres::Jet<double, kJetSize>;

template <typename T>
bool ProjectWith(LensModel lens, const T* params, const T* p_cam, T* q) {
  return VisitLensModel(lens, [&](auto m) { return decltype(m)::Project(params, p_cam, q); });
}

template <typename T>
bool UnprojectWith(LensModel lens, const T* params, const T* q, T* x, T* y) {
  return VisitLensModel(lens, [&](auto m) { return decltype(m)::Unproject(params, q, x, y); });
}
}  // namespace

// Jacobians through forward-mode autodiff (ceres::Jet) of the same templated code that Ceres
// cost functions use, so there is one formula; tests check it against central differences.
bool CameraModel::Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* q,
                          Eigen::Matrix<double, 2, 3>* dq_dp,
                          Eigen::Matrix<double, 2, Eigen::Dynamic>* dq_dintrinsics) const {
  const int n = static_cast<int>(intrinsics.size());
  if (!dq_dp && !dq_dintrinsics) {
    double out[2];
    if (!ProjectWith(lens, intrinsics.data(), p_cam.data(), out)) return false;
    if (q) *q = Eigen::Vector2d(out[0], out[1]);
    return true;
  }
  Jet p[3], params[kMaxIntrinsics], out[2];
  for (int i = 0; i < 3; ++i) p[i] = Jet(p_cam[i], i);
  for (int i = 0; i < n; ++i) params[i] = Jet(intrinsics[i], 3 + i);
  if (!ProjectWith(lens, params, p, out)) return false;
  if (q) *q = Eigen::Vector2d(out[0].a, out[1].a);
  if (dq_dp) {
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) (*dq_dp)(r, c) = out[r].v[c];
  }
  if (dq_dintrinsics) {
    dq_dintrinsics->resize(2, n);
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < n; ++c) (*dq_dintrinsics)(r, c) = out[r].v[3 + c];
  }
  return true;
}

bool CameraModel::Unproject(const Eigen::Vector2d& q_px, Eigen::Vector3d* v,
                            Eigen::Matrix<double, 3, 2>* dv_dq,
                            Eigen::Matrix<double, 3, Eigen::Dynamic>* dv_dintrinsics) const {
  const int n = static_cast<int>(intrinsics.size());
  if (!dv_dq && !dv_dintrinsics) {
    double x, y;
    if (!UnprojectWith(lens, intrinsics.data(), q_px.data(), &x, &y)) return false;
    if (v) *v = Eigen::Vector3d(x, y, 1.0);
    return true;
  }
  Jet q[2], params[kMaxIntrinsics], x, y;
  for (int i = 0; i < 2; ++i) q[i] = Jet(q_px[i], i);
  for (int i = 0; i < n; ++i) params[i] = Jet(intrinsics[i], 3 + i);
  if (!UnprojectWith(lens, params, q, &x, &y)) return false;
  if (v) *v = Eigen::Vector3d(x.a, y.a, 1.0);
  if (dv_dq) {
    dv_dq->setZero();
    for (int c = 0; c < 2; ++c) {
      (*dv_dq)(0, c) = x.v[c];
      (*dv_dq)(1, c) = y.v[c];
    }
  }
  if (dv_dintrinsics) {
    dv_dintrinsics->setZero(3, n);
    for (int c = 0; c < n; ++c) {
      (*dv_dintrinsics)(0, c) = x.v[3 + c];
      (*dv_dintrinsics)(1, c) = y.v[3 + c];
    }
  }
  return true;
}

}  // namespace stereocal
