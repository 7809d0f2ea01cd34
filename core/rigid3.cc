#include "core/rigid3.h"

#include <algorithm>
#include <cmath>

namespace stereocal {

Eigen::Matrix4d Rigid3::Matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = RotationMatrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-12) {
    // First order: q = (1, r/2), exact enough at this angle and avoids 0/0.
    return Eigen::Quaterniond(1.0, 0.5 * r.x(), 0.5 * r.y(), 0.5 * r.z()).normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle));
}

Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // shortest rotation, angle in [0, pi]
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

double RotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return RotationVectorFromQuaternion(a.conjugate() * b).norm();
}

Rigid3 Rigid3::FromRt(const double* rt) {
  return Rigid3(QuaternionFromRotationVector(Eigen::Vector3d(rt[0], rt[1], rt[2])),
                Eigen::Vector3d(rt[3], rt[4], rt[5]));
}

void Rigid3::ToRt(double* rt) const {
  const Eigen::Vector3d r = RotationVectorFromQuaternion(rotation);
  for (int i = 0; i < 3; ++i) {
    rt[i] = r[i];
    rt[3 + i] = translation[i];
  }
}

Rigid3 Rigid3::FromRollPitchYaw(double roll, double pitch, double yaw, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  return Rigid3(q, t);
}

Rigid3 InterpolatePose(const Rigid3& a, const Rigid3& b, double alpha) {
  return Rigid3(a.rotation.slerp(alpha, b.rotation),
                (1.0 - alpha) * a.translation + alpha * b.translation);
}

Eigen::Vector3d Rigid3::RollPitchYaw() const {
  // R = Rz(y) Ry(p) Rx(r): R20 = -sin p, R21 = cos p sin r, R22 = cos p cos r,
  // R10 = sin y cos p, R00 = cos y cos p.
  const Eigen::Matrix3d R = RotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

}  // namespace stereocal
