// `stereocal perturb` (sim/perturb.h): the changed calibration's angles in calibration.json's
// convention, a known point's pixel against the written truth model, the rows of the perturbed
// pair rectified with the changed calibration (SIFT matches' vertical disparity), the refusal of
// a distorted calibration, links and --force.
#include "sim/perturb.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calibration_io.h"
#include "core/session.h"
#include "eval/rectification.h"
#include "tests/eval/synthetic_session.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;

namespace {

constexpr double kRadPerDeg = M_PI / 180.0;

// A rectified rig: identical pinhole cameras, right 0.5 m to the right, no rotation.
StereoRig RectifiedRig() {
  StereoRig rig;
  rig.left = CameraModel(LensModel::kPinhole, {300, 300, 160.5, 119.5}, 320, 240);
  rig.right = rig.left;
  rig.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.5, 0, 0));
  return rig;
}

struct PerturbFixture {
  test::TempDir dir{"perturb"};
  std::string session = dir / "session", cal = dir / "cal", out = dir / "perturbed";
  StereoRig rig = RectifiedRig();
  PerturbFixture() {
    test::WriteSyntheticSession(session, {2, false, 320, 240, rig});
    Calibration c;
    c.rig = rig;
    WriteCalDir(cal, c, false);
  }
  sim::PerturbOptions Options(const Eigen::Vector3d& rpy_deg, double focal_scale) const {
    sim::PerturbOptions o;
    o.session = session;
    o.out = out;
    o.cal = cal;
    o.right_rotation_deg = rpy_deg;
    o.right_focal_scale = focal_scale;
    o.threads = 2;
    return o;
  }
};

// Median |dy| of SIFT matches of a pair rectified with `rig`.
double MedianAbsDy(const StereoRig& rig, const StereoPairFiles& pair) {
  const eval::RectificationMaps maps = eval::Rectify(rig);
  cv::Mat lr, rr;
  eval::RectifyPair(maps, cv::imread(pair.left_path, cv::IMREAD_GRAYSCALE),
                    cv::imread(pair.right_path, cv::IMREAD_GRAYSCALE), &lr, &rr);
  eval::RectificationQualityMeter meter;
  meter.Add(lr, rr);
  const eval::RectificationQuality q = meter.Finish(lr.size());
  REQUIRE(q.matches.size() > 50);
  return q.median_abs_dy_px;
}

}  // namespace

TEST_CASE("perturb: truth angles in relative_deg's convention, homography against the model",
          "[unit][sim][perturb]") {
  PerturbFixture f;
  const Eigen::Vector3d rpy_deg(0.2, 0.3, 0.5);
  const sim::PerturbSummary s = sim::PerturbSession(f.Options(rpy_deg, 1.01));
  CHECK(s.right_images == 2);
  const Calibration truth = ReadCalDir(f.out + "/truth");
  // calibration.json's relative_deg: left_from_right = Ry(yaw) Rx(pitch) Rz(roll).
  const Eigen::Matrix3d R = truth.rig.right_from_left.RotationMatrix().transpose();
  CHECK(std::atan2(R(1, 0), R(1, 1)) / kRadPerDeg == Approx(0.2).margin(1e-9));
  CHECK(std::asin(-R(1, 2)) / kRadPerDeg == Approx(0.3).margin(1e-9));
  CHECK(std::atan2(R(0, 2), R(2, 2)) / kRadPerDeg == Approx(0.5).margin(1e-9));
  CHECK(truth.rig.right.fx() == Approx(303));
  CHECK(truth.rig.right.cx() == Approx(160.5));
  // The right camera turned about its centre: the centre did not move.
  const Eigen::Vector3d centre = truth.rig.right_from_left.Inverse().translation;
  CHECK((centre - Eigen::Vector3d(0.5, 0, 0)).norm() < 1e-12);
  // A point 7 m away: its pixel in the old and in the changed right camera, by projection.
  const Eigen::Vector3d x_left(-0.8, 0.4, 7.0);
  Eigen::Vector2d q_old, q_new;
  REQUIRE(f.rig.right.Project(f.rig.right_from_left * x_left, &q_old));
  REQUIRE(truth.rig.right.Project(truth.rig.right_from_left * x_left, &q_new));
  const Eigen::Vector3d h = s.homography * q_old.homogeneous();
  CHECK((h.hnormalized() - q_new).norm() < 1e-9);
  // +yaw turns the right camera to the right: the point moves left, disparity grows.
  CHECK(q_new.x() < q_old.x() - 300 * 0.5 * kRadPerDeg * 0.9);
}

TEST_CASE("perturb: the warped image moves a bright dot where the changed model projects it",
          "[unit][sim][perturb]") {
  PerturbFixture f;
  const Session in = Session::Open(f.session);
  const Eigen::Vector2d dot(200.0, 130.0);
  cv::Mat right = cv::Mat::zeros(240, 320, CV_8U);
  cv::circle(right, cv::Point(200, 130), 3, cv::Scalar(255), cv::FILLED);
  cv::GaussianBlur(right, right, cv::Size(0, 0), 1.5);
  REQUIRE(cv::imwrite(in.frames(1)[0].path, right));
  sim::PerturbSession(f.Options(Eigen::Vector3d(0.4, -0.6, 1.5), 0.98));
  const cv::Mat warped = cv::imread(Session::Open(f.out).frames(1)[0].path, cv::IMREAD_GRAYSCALE);
  const cv::Moments m = cv::moments(warped);
  const Eigen::Vector2d seen(m.m10 / m.m00, m.m01 / m.m00);
  // The dot's ray 10 m out, seen by the changed right camera from the written truth.
  const Calibration truth = ReadCalDir(f.out + "/truth");
  Eigen::Vector3d ray;
  REQUIRE(f.rig.right.Unproject(dot, &ray));
  const Eigen::Vector3d x_left = f.rig.right_from_left.Inverse() * (10.0 * ray.normalized());
  Eigen::Vector2d expected;
  REQUIRE(truth.rig.right.Project(truth.rig.right_from_left * x_left, &expected));
  INFO("seen " << seen.transpose() << " expected " << expected.transpose());
  CHECK((seen - expected).norm() < 0.05);
  CHECK((seen - dot).norm() > 5);
}

TEST_CASE("perturb: rectified with the changed calibration the rows match again",
          "[unit][sim][perturb]") {
  PerturbFixture f;
  sim::PerturbSession(f.Options(Eigen::Vector3d(0.3, 0.4, 0.5), 1.01));
  const StereoPairFiles original = Session::Open(f.session).Pairs().front();
  const StereoPairFiles perturbed = Session::Open(f.out).Pairs().front();
  const StereoRig changed = ReadCalDir(f.out + "/truth").rig;
  CHECK(MedianAbsDy(f.rig, original) < 0.05);
  CHECK(MedianAbsDy(changed, perturbed) < 0.05);
  // The old calibration on the perturbed pair: pitch 0.4 deg = 2 px of vertical disparity.
  CHECK(MedianAbsDy(f.rig, perturbed) > 1.0);
}

TEST_CASE("perturb: refuses a distorted calibration; links the rest; needs --force",
          "[unit][sim][perturb]") {
  PerturbFixture f;
  Calibration distorted;
  distorted.rig = test::SyntheticTruthRig();
  WriteCalDir(f.dir / "distorted", distorted, false);
  sim::PerturbOptions o = f.Options(Eigen::Vector3d(0, 0, 0.05), 1.0);
  o.cal = f.dir / "distorted";
  test::ExpectInputError([&] { sim::PerturbSession(o); }, {"distorted", "distortion"});
  CHECK_FALSE(fs::exists(f.out));

  o = f.Options(Eigen::Vector3d(0, 0, 0.05), 1.0);
  sim::PerturbSession(o);
  const Session in = Session::Open(f.session), out = Session::Open(f.out);
  CHECK(fs::equivalent(in.frames(0)[0].path, out.frames(0)[0].path));
  CHECK(out.info().source.find("yaw 0.05 deg") != std::string::npos);
  CHECK(out.HasTruth());
  test::ExpectInputError([&] { sim::PerturbSession(o); }, {"perturbed", "--force"});
  o.force = true;
  CHECK(sim::PerturbSession(o).right_images == 2);
  o.right_focal_scale = 0;
  test::ExpectInputError([&] { sim::PerturbSession(o); }, {"--right-focal-scale"});
}
