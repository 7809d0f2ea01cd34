// Every registered lens model (core/lens_models.h): names and counts against mrcal, projection
// against libmrcal (mrcal_project) and OpenCV (cv::projectPoints, where OpenCV has the model),
// unprojection round trips, every Jacobian against central differences, and every calibration
// file reader / writer (CALDIR, mrcal .cameramodel, OpenCV YAML, ROS, Kalibr).
#include <catch2/catch.hpp>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "core/calibration_io.h"
#include "core/camera_model.h"
#include "core/lens_models.h"
#include "tests/core/lens_sample.h"
#include "tests/test_util.h"

extern "C" {
#include <mrcal/mrcal.h>
}

using namespace stereocal;

namespace {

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

const std::vector<LensModel> kModels = test::RegisteredModels();
using test::RandomCamera;
}  // namespace

TEST_CASE("Lens model names and counts match mrcal", "[unit][core]") {
  REQUIRE(kModels.size() == std::tuple_size_v<LensModels>);
  ForEachLensModel([](auto model) {
    using M = decltype(model);
    INFO(M::kName);
    mrcal_lensmodel_t m = MrcalModel(M::kModel);
    CHECK(mrcal_lensmodel_num_params(&m) == M::kNumParams);
    CHECK(NumIntrinsics(M::kModel) == M::kNumParams);
    CHECK(LensModelName(M::kModel) == M::kName);
    CHECK(LensModelFromName(M::kName) == M::kModel);
    CHECK(std::string(IntrinsicName(M::kModel, 0)) == "fx");  // mrcal's core comes first
    for (int i = 0; i < M::kNumParams; ++i)
      CHECK(std::string(IntrinsicName(M::kModel, i)) == M::kParamNames[i]);
    CHECK(std::string(IntrinsicName(M::kModel, M::kNumParams)) == "?");
    if (M::kOpenCVDistortion >= 0) {
      CHECK(LensModelForDistortionCount(M::kOpenCVDistortion) == M::kModel);
      CHECK(OpenCVDistortionCount(M::kModel) == M::kOpenCVDistortion);
    }
    CHECK_THAT(SupportedLensModels(), Catch::Contains(M::kName));
  });
  // Hand-written: the names mrcal uses for OPENCV8's parameters (mrcal doc/lensmodels.org).
  CHECK(std::string(IntrinsicName(LensModel::kOpenCV8, 11)) == "k6");
  CHECK(std::string(IntrinsicName(LensModel::kOpenCV5, 8)) == "k3");
  CHECK(!LensModelFromName("LENSMODEL_CAHVOR"));
  CHECK(!LensModelForDistortionCount(14));
  CHECK(LensModelFromName("opencv8") == LensModel::kOpenCV8);
}

TEST_CASE("The supported distortion counts are the registry's", "[unit][core]") {
  // Hand-written: OpenCV's distCoeffs lengths of PINHOLE, OPENCV4, OPENCV5 and OPENCV8.
  CHECK(SupportedDistortionCounts() == "0, 4, 5 or 8");
  // Every count the message names has a model, and no other count up to OpenCV's 14 has one.
  std::istringstream listed(SupportedDistortionCounts());
  std::set<int> named;
  for (std::string word; listed >> word;)
    if (word != "or") named.insert(std::stoi(word));  // "4," reads as 4
  for (int n = 0; n <= 14; ++n) {
    INFO(n);
    CHECK((named.count(n) == 1) == LensModelForDistortionCount(n).has_value());
  }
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
      // OpenCV where it has the model (its distCoeffs hold the model's distortion as is).
      const bool in_opencv = OpenCVDistortionCount(lens) >= 0;
      std::vector<cv::Point2d> cv_q;
      cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
      if (in_opencv)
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
        if (!in_opencv) continue;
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

namespace {

// Pixels of fixed points under `a` and `b` agree to 1e-9 px (a file may store a model as a larger
// one with zero terms: ROS plumb_bob holds PINHOLE and OPENCV4 as OPENCV5).
void RequireSameProjection(const CameraModel& a, const CameraModel& b) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  std::mt19937 rng(5);
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d p = RandomPointInView(a, rng);
    Eigen::Vector2d qa, qb;
    REQUIRE(a.Project(p, &qa));
    REQUIRE(b.Project(p, &qb));
    CHECK((qa - qb).norm() < 1e-9);
  }
}

void RequireSameCamera(const CameraModel& a, const CameraModel& b) {
  CHECK(LensModelName(b.lens) == LensModelName(a.lens));
  REQUIRE(b.intrinsics.size() == a.intrinsics.size());
  for (size_t i = 0; i < a.intrinsics.size(); ++i)
    CHECK(std::abs(b.intrinsics[i] - a.intrinsics[i]) <= 1e-12 * std::abs(a.intrinsics[i]) + 1e-15);
  RequireSameProjection(a, b);
}

// Kalibr's camchain for a pinhole camera: distortion_model none (PINHOLE) or radtan (OPENCV4).
std::string KalibrCamera(const CameraModel& c) {
  std::ostringstream s;
  s.precision(17);
  s << "  camera_model: pinhole\n  intrinsics: [" << c.fx() << ", " << c.fy() << ", " << c.cx()
    << ", " << c.cy() << "]\n  resolution: [" << c.width << ", " << c.height << "]\n";
  const std::vector<double> d = c.Distortion();
  if (d.empty()) return s.str() + "  distortion_model: none\n  distortion_coeffs: []\n";
  s << "  distortion_model: radtan\n  distortion_coeffs: [" << d[0] << ", " << d[1] << ", " << d[2]
    << ", " << d[3] << "]\n";
  return s.str();
}

std::string KalibrCamchain(const Calibration& cal) {
  const Eigen::Matrix3d R = cal.rig.right_from_left.RotationMatrix();
  const Eigen::Vector3d t = cal.rig.right_from_left.translation;
  std::ostringstream s;
  s.precision(17);
  s << "cam0:\n" << KalibrCamera(cal.rig.left) << "cam1:\n" << KalibrCamera(cal.rig.right);
  s << "  T_cn_cnm1:\n";
  for (int r = 0; r < 3; ++r)
    s << "  - [" << R(r, 0) << ", " << R(r, 1) << ", " << R(r, 2) << ", " << t[r] << "]\n";
  s << "  - [0.0, 0.0, 0.0, 1.0]\n";
  return s.str();
}

}  // namespace

TEST_CASE("Every lens model round trips through every calibration reader and writer",
          "[unit][core][io]") {
  std::mt19937 rng(19);
  test::TempDir tmp("lens");
  for (LensModel lens : kModels) {
    INFO(LensModelName(lens));
    Calibration cal;
    cal.rig.left = RandomCamera(lens, rng);
    cal.rig.right = RandomCamera(lens, rng);
    cal.rig.right_from_left = Rigid3(
        Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix(),
        Eigen::Vector3d(-0.30, 0.002, -0.001));
    const std::string dir = tmp / LensModelName(lens);
    WriteCalDir(dir, cal, false);

    const Calibration caldir = ReadCalDir(dir);  // left/right .cameramodel + calibration.json
    RequireSameCamera(cal.rig.left, caldir.rig.left);
    RequireSameCamera(cal.rig.right, caldir.rig.right);
    CHECK(caldir.info.at("left").at("lensmodel") == LensModelName(lens));
    CHECK(caldir.info.at("left").at("intrinsics").size() == cal.rig.left.intrinsics.size());
    RequireSameCamera(cal.rig.right, ReadMrcalCameraModel(dir + "/right.cameramodel").camera);

    // opencv.yml and ros/ (a model OpenCV cannot hold has neither: WriteCalDir refuses it by name).
    const Calibration opencv = ReadOpenCvYaml(dir + "/opencv.yml");
    RequireSameCamera(cal.rig.left, opencv.rig.left);
    RequireSameCamera(cal.rig.right, opencv.rig.right);
    const Calibration ros = ReadRosStereoPair(dir + "/ros/left.yaml", dir + "/ros/right.yaml");
    RequireSameProjection(cal.rig.left, ros.rig.left);
    RequireSameProjection(cal.rig.right, ros.rig.right);
    CHECK((ros.rig.right_from_left.translation - cal.rig.right_from_left.translation).norm() <
          1e-12);

    // Kalibr (read only) holds pinhole-none and pinhole-radtan: PINHOLE and OPENCV4.
    if (OpenCVDistortionCount(lens) > 4) continue;
    const std::string camchain = test::WriteFile(dir + "-camchain.yaml", KalibrCamchain(cal));
    const Calibration kalibr = ReadKalibrCamchain(camchain);
    RequireSameProjection(cal.rig.left, kalibr.rig.left);
    RequireSameProjection(cal.rig.right, kalibr.rig.right);
    CHECK((kalibr.rig.right_from_left.translation - cal.rig.right_from_left.translation).norm() <
          1e-12);
  }
}
