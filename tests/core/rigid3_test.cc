#include "core/rigid3.h"

#include <catch2/catch.hpp>
#include <random>

using namespace stereocal;

namespace {
Rigid3 RandomRigid(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Rigid3(q.normalized(), Eigen::Vector3d(n(rng), n(rng), n(rng)));
}
}  // namespace

TEST_CASE("Rigid3 compose, inverse and action agree with 4x4 matrices", "[unit][core]") {
  std::mt19937 rng(1);
  for (int i = 0; i < 50; ++i) {
    const Rigid3 b_from_a = RandomRigid(rng), c_from_b = RandomRigid(rng);
    const Eigen::Vector3d x(0.3, -1.2, 4.0);
    const Eigen::Matrix4d m = c_from_b.Matrix() * b_from_a.Matrix();
    CHECK(((c_from_b * b_from_a).Matrix() - m).norm() < 1e-12);
    CHECK(((b_from_a.Inverse() * b_from_a).Matrix() - Eigen::Matrix4d::Identity()).norm() < 1e-12);
    const Eigen::Vector3d y = b_from_a * x;
    CHECK((y - (b_from_a.Matrix() * x.homogeneous()).head<3>()).norm() < 1e-12);
  }
}

TEST_CASE("Rigid3 rt round trip, Rodrigues against Eigen AngleAxis", "[unit][core]") {
  std::mt19937 rng(2);
  for (int i = 0; i < 50; ++i) {
    const Rigid3 t = RandomRigid(rng);
    double rt[6];
    t.ToRt(rt);
    const Eigen::Vector3d r(rt[0], rt[1], rt[2]);
    CHECK(r.norm() <= M_PI + 1e-12);
    const Eigen::AngleAxisd aa(r.norm(), r.normalized());
    CHECK((aa.toRotationMatrix() - t.RotationMatrix()).norm() < 1e-12);
    const Rigid3 back = Rigid3::FromRt(rt);
    CHECK((back.Matrix() - t.Matrix()).norm() < 1e-12);
  }
  const double tiny[6] = {1e-14, -2e-14, 3e-15, 1, 2, 3};
  CHECK(RotationVectorFromQuaternion(Rigid3::FromRt(tiny).rotation)
            .isApprox(Eigen::Vector3d(1e-14, -2e-14, 3e-15), 1e-6));
}

TEST_CASE("Roll/pitch/yaw convention: nav_from_body = Rz(yaw) Ry(pitch) Rx(roll)", "[unit][core]") {
  // Heading 90 deg (east): the bow (body x) points east = NED y.
  const Rigid3 east = Rigid3::FromRollPitchYaw(0, 0, M_PI / 2);
  CHECK((east * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-12);
  // Positive pitch raises the bow: body x gets a negative down (NED z) component.
  const Rigid3 up = Rigid3::FromRollPitchYaw(0, 0.1, 0);
  CHECK((up * Eigen::Vector3d::UnitX()).z() < 0);
  // Positive roll lowers starboard: body y gets a positive down component.
  const Rigid3 roll = Rigid3::FromRollPitchYaw(0.1, 0, 0);
  CHECK((roll * Eigen::Vector3d::UnitY()).z() > 0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.4, 1.4);
  for (int i = 0; i < 100; ++i) {
    const double r = u(rng) * 2, p = u(rng), y = u(rng) * 2;
    const Eigen::Vector3d rpy = Rigid3::FromRollPitchYaw(r, p, y).RollPitchYaw();
    CHECK(rpy.x() == Approx(r).margin(1e-12));
    CHECK(rpy.y() == Approx(p).margin(1e-12));
    CHECK(rpy.z() == Approx(y).margin(1e-12));
  }
}

TEST_CASE("InterpolatePose: endpoints, linear translation, SLERP the short way", "[unit][core]") {
  const Rigid3 a = Rigid3::FromRollPitchYaw(0.01, -0.02, 359.0 * M_PI / 180, {1, 2, 3});
  const Rigid3 b = Rigid3::FromRollPitchYaw(0.01, -0.02, 1.0 * M_PI / 180, {3, 2, -1});
  CHECK(RotationAngleBetween(InterpolatePose(a, b, 0).rotation, a.rotation) < 1e-12);
  CHECK(RotationAngleBetween(InterpolatePose(a, b, 1).rotation, b.rotation) < 1e-12);
  const Rigid3 mid = InterpolatePose(a, b, 0.5);
  CHECK((mid.translation - Eigen::Vector3d(2, 2, 1)).norm() < 1e-12);
  // Half-way between yaw 359 and 1 deg is yaw 0 (roll and pitch unchanged), not 180.
  const Rigid3 expected = Rigid3::FromRollPitchYaw(0.01, -0.02, 0.0);
  CHECK(RotationAngleBetween(mid.rotation, expected.rotation) < 1e-6);
}
