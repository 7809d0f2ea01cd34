// Rigid transforms. Named b_from_a: x_b = b_from_a * x_a (docs/conventions.md).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stereocal {

struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // unit quaternion
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3() = default;
  Rigid3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t)
      : rotation(q.normalized()), translation(t) {}
  Rigid3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t)
      : rotation(Eigen::Quaterniond(R).normalized()), translation(t) {}

  Eigen::Matrix3d RotationMatrix() const { return rotation.toRotationMatrix(); }
  Eigen::Matrix4d Matrix() const;

  // c_from_a = c_from_b * b_from_a
  Rigid3 operator*(const Rigid3& b_from_a) const {
    return Rigid3(rotation * b_from_a.rotation, rotation * b_from_a.translation + translation);
  }
  Eigen::Vector3d operator*(const Eigen::Vector3d& x_a) const {
    return rotation * x_a + translation;
  }
  Rigid3 Inverse() const {
    const Eigen::Quaterniond qi = rotation.conjugate();
    return Rigid3(qi, -(qi * translation));
  }

  // mrcal's rt: rt[0..2] Rodrigues rotation vector (axis * angle), rt[3..5] translation.
  // mrcal's rt_b_a means the same as b_from_a here.
  static Rigid3 FromRt(const double* rt);
  void ToRt(double* rt) const;

  // nav_from_body = Rz(yaw) Ry(pitch) Rx(roll), radians (docs/conventions.md).
  static Rigid3 FromRollPitchYaw(double roll, double pitch, double yaw,
                                 const Eigen::Vector3d& t = Eigen::Vector3d::Zero());
  // Inverse of FromRollPitchYaw for the rotation part; pitch in [-pi/2, pi/2].
  Eigen::Vector3d RollPitchYaw() const;
};

// Rodrigues vector <-> rotation. AngleAxis near zero is handled (no division by the angle).
Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& r);
Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& q);

// Pose between a (alpha = 0) and b (alpha = 1): linear in translation, SLERP in rotation (Eigen's
// slerp takes the short way round: yaw 359 deg -> 1 deg passes through 0, not 180). The one
// interpolation of the navigation tracks (core NavTrack, eval's truth pose tracks).
Rigid3 InterpolatePose(const Rigid3& a, const Rigid3& b, double alpha);

// Rotation angle of a, relative to b, in radians: |log(a^-1 b)|.
double RotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace stereocal
