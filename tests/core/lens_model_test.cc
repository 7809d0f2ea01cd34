// Projection against libmrcal (mrcal_project) and OpenCV (cv::projectPoints), unprojection round
// trips, and every Jacobian against central differences.
#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>
#include <random>

#include "core/camera_model.h"
#include "tests/test_util.h"

extern "C" {
#include <mrcal/mrcal.h>
}

using namespace stereocal;

namespace {

// Random intrinsics in the valid domain, of the thesis's order of magnitude.
CameraModel RandomCamera(LensModel lens, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> p = {1238 + 50 * u(rng), 1238 + 50 * u(rng), 612 + 20 * u(rng),
                           512 + 20 * u(rng)};
  if (lens != LensModel::kPinhole) {
    p.push_back(-0.40 + 0.05 * u(rng));  // k1
    p.push_back(0.22 + 0.03 * u(rng));   // k2
    p.push_back(0.001 * u(rng));         // p1
    p.push_back(0.001 * u(rng));         // p2
  }
  if (lens == LensModel::kOpenCV5 || lens == LensModel::kOpenCV8) p.push_back(-0.1 + 0.04 * u(rng));
  if (lens == LensModel::kOpenCV8) {
    p.push_back(0.05 * u(rng));
    p.push_back(0.02 * u(rng));
    p.push_back(0.01 * u(rng));
  }
  return CameraModel(lens, p, 1224, 1024);
}

// Points in front of the camera that land inside the 1224x1024 imager (plus a margin).
Eigen::Vector3d RandomPointInView(const CameraModel& cam, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(-40, cam.width + 40), uy(-40, cam.height + 40),
      uz(2, 100);
  for (;;) {
    Eigen::Vector3d v;
    if (cam.Unproject(Eigen::Vector2d(ux(rng), uy(rng)), &v)) return v * uz(rng);
  }
}

mrcal_lensmodel_t MrcalModel(LensModel lens) {
  mrcal_lensmodel_t m;
  REQUIRE(mrcal_lensmodel_from_name(&m, LensModelName(lens).c_str()));
  return m;
}

const LensModel kModels[] = {LensModel::kPinhole, LensModel::kOpenCV4, LensModel::kOpenCV5,
                             LensModel::kOpenCV8};
}  // namespace

TEST_CASE("Lens model names and counts match mrcal", "[unit][core]") {
  for (LensModel lens : kModels) {
    mrcal_lensmodel_t m = MrcalModel(lens);
    CHECK(mrcal_lensmodel_num_params(&m) == NumIntrinsics(lens));
    CHECK(LensModelFromName(LensModelName(lens)) == lens);
  }
  CHECK(!LensModelFromName("LENSMODEL_CAHVOR"));
  CHECK(LensModelFromName("opencv8") == LensModel::kOpenCV8);
}

TEST_CASE("Projection equals mrcal_project and cv::projectPoints", "[unit][core]") {
  std::mt19937 rng(7);
  for (LensModel lens : kModels) {
    INFO(LensModelName(lens));
    mrcal_lensmodel_t mm = MrcalModel(lens);
    for (int trial = 0; trial < 20; ++trial) {
      const CameraModel cam = RandomCamera(lens, rng);
      std::vector<cv::Point3d> cv_points;
      std::vector<Eigen::Vector3d> points;
      for (int i = 0; i < 50; ++i) {
        points.push_back(RandomPointInView(cam, rng));
        cv_points.emplace_back(points.back().x(), points.back().y(), points.back().z());
      }
      std::vector<cv::Point2d> cv_q;
      cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
      cv::projectPoints(cv_points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cam.Distortion(),
                        cv_q);
      for (size_t i = 0; i < points.size(); ++i) {
        Eigen::Vector2d q;
        REQUIRE(cam.Project(points[i], &q));
        mrcal_point3_t p = {{points[i].x(), points[i].y(), points[i].z()}};
        mrcal_point2_t qm;
        REQUIRE(mrcal_project(&qm, nullptr, nullptr, &p, 1, &mm, cam.intrinsics.data()));
        CHECK(std::abs(q.x() - qm.x) < 1e-9);
        CHECK(std::abs(q.y() - qm.y) < 1e-9);
        CHECK(std::abs(q.x() - cv_q[i].x) < 1e-9);
        CHECK(std::abs(q.y() - cv_q[i].y) < 1e-9);
      }
    }
  }
}

TEST_CASE("Projection Jacobians equal mrcal's and central differences", "[unit][core]") {
  std::mt19937 rng(11);
  for (LensModel lens : kModels) {
    INFO(LensModelName(lens));
    const int n = NumIntrinsics(lens);
    mrcal_lensmodel_t mm = MrcalModel(lens);
    for (int trial = 0; trial < 20; ++trial) {
      const CameraModel cam = RandomCamera(lens, rng);
      const Eigen::Vector3d p = RandomPointInView(cam, rng);
      Eigen::Vector2d q;
      Eigen::Matrix<double, 2, 3> dq_dp;
      Eigen::Matrix<double, 2, Eigen::Dynamic> dq_dintrinsics;
      REQUIRE(cam.Project(p, &q, &dq_dp, &dq_dintrinsics));

      const Eigen::MatrixXd num_dp = test::NumericJacobian(
          [&](const Eigen::VectorXd& x) {
            Eigen::Vector2d out;
            cam.Project(x, &out);
            return Eigen::VectorXd(out);
          },
          p, 1e-6);
      CHECK((num_dp - dq_dp).norm() < 1e-5 * (1 + dq_dp.norm()));

      const Eigen::VectorXd theta = Eigen::Map<const Eigen::VectorXd>(cam.intrinsics.data(), n);
      const Eigen::MatrixXd num_dtheta = test::NumericJacobian(
          [&](const Eigen::VectorXd& x) {
            CameraModel c = cam;
            c.intrinsics.assign(x.data(), x.data() + n);
            Eigen::Vector2d out;
            c.Project(p, &out);
            return Eigen::VectorXd(out);
          },
          theta, 1e-7);
      CHECK((num_dtheta - dq_dintrinsics).norm() < 1e-4 * (1 + dq_dintrinsics.norm()));

      // mrcal's own gradients: dq_dp (2x3) and dq_dintrinsics (2 x n, row-major).
      mrcal_point3_t pm = {{p.x(), p.y(), p.z()}};
      mrcal_point2_t qm;
      mrcal_point3_t dq_dp_m[2];
      std::vector<double> dq_di_m(2 * n);
      REQUIRE(mrcal_project(&qm, dq_dp_m, dq_di_m.data(), &pm, 1, &mm, cam.intrinsics.data()));
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 3; ++c) CHECK(std::abs(dq_dp(r, c) - dq_dp_m[r].xyz[c]) < 1e-6);
        for (int c = 0; c < n; ++c)
          CHECK(std::abs(dq_dintrinsics(r, c) - dq_di_m[r * n + c]) <
                1e-8 * (1 + std::abs(dq_di_m[r * n + c])));
      }
    }
  }
}

TEST_CASE("Unproject inverts Project and its Jacobians match central differences", "[unit][core]") {
  std::mt19937 rng(13);
  for (LensModel lens : kModels) {
    INFO(LensModelName(lens));
    const int n = NumIntrinsics(lens);
    for (int trial = 0; trial < 20; ++trial) {
      const CameraModel cam = RandomCamera(lens, rng);
      for (int i = 0; i < 20; ++i) {
        const Eigen::Vector3d p = RandomPointInView(cam, rng);
        Eigen::Vector2d q, q2;
        REQUIRE(cam.Project(p, &q));
        Eigen::Vector3d v;
        Eigen::Matrix<double, 3, 2> dv_dq;
        Eigen::Matrix<double, 3, Eigen::Dynamic> dv_dintrinsics;
        REQUIRE(cam.Unproject(q, &v, &dv_dq, &dv_dintrinsics));
        CHECK((v - p / p.z()).norm() < 1e-12);
        REQUIRE(cam.Project(v, &q2));
        CHECK((q2 - q).norm() < 1e-9);

        const Eigen::MatrixXd num_dq = test::NumericJacobian(
            [&](const Eigen::VectorXd& x) {
              Eigen::Vector3d out;
              cam.Unproject(x, &out);
              return Eigen::VectorXd(out);
            },
            q, 1e-6);
        CHECK((num_dq - dv_dq).norm() < 1e-8);
        const Eigen::VectorXd theta = Eigen::Map<const Eigen::VectorXd>(cam.intrinsics.data(), n);
        const Eigen::MatrixXd num_dtheta = test::NumericJacobian(
            [&](const Eigen::VectorXd& x) {
              CameraModel c = cam;
              c.intrinsics.assign(x.data(), x.data() + n);
              Eigen::Vector3d out;
              c.Unproject(q, &out);
              return Eigen::VectorXd(out);
            },
            theta, 1e-7);
        CHECK((num_dtheta - dv_dintrinsics).norm() < 1e-6 * (1 + dv_dintrinsics.norm()));
      }
    }
  }
}

TEST_CASE("Outside the valid domain project and unproject say so", "[unit][core]") {
  std::mt19937 rng(17);
  const CameraModel cam = RandomCamera(LensModel::kOpenCV5, rng);
  Eigen::Vector2d q;
  CHECK(!cam.Project(Eigen::Vector3d(0, 0, -1), &q));
  CHECK(!cam.Project(Eigen::Vector3d(1, 1, 0), &q));
  // Far beyond the fold of k1 = -0.4 (r ~ 0.9): no valid ray.
  Eigen::Vector3d v;
  CHECK(!cam.Unproject(Eigen::Vector2d(cam.cx() + 20 * cam.fx(), cam.cy()), &v));
  CHECK_THROWS(CameraModel(LensModel::kOpenCV5, {1, 2, 3}, 10, 10));
  CHECK_THROWS(CameraModel(LensModel::kPinhole, {1000, 1000, 1, 1}, 0, 10));
}
