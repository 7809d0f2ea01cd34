// The reference calibration's .cameramodel files as mrcal's tools read them: python3-mrcal finds
// the optimization_inputs of the solve the mrcal backend ran (same residuals, already optimal),
// and its projection_uncertainty() agrees with the suite's own (ProjectionCovariance). The files
// survive our readers and writers; the OpenCV backend's files say they have none.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/calibration_io.h"
#include "tests/test_util.h"
#include "tests/zhang/synthetic.h"
#include "zhang/reference_calibrator.h"
#include "zhang/valid_intrinsics_region.h"

using namespace stereocal;
using namespace stereocal::zhang;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

bool HavePythonMrcal() {
  return test::Run(std::string(STEREOCAL_PYTHON) + " -c 'import mrcal'").exit_code == 0;
}

// Board poses left_from_board of the synthetic rig that put the board's centre at the imager's
// centre and towards its four corners in the left camera, and towards the corners in the right
// one, each tilted three ways, at 0.5 m: the data reach both cameras' corners, where the
// uncertainty is compared (beyond the data mrcal's regularisation adds information the suite's
// covariance does not have; docs/reference-calibration.md).
std::vector<Rigid3> CornerCoveringPoses(const test::SyntheticRig& rig) {
  const std::vector<Eigen::Vector2d> corners = {{200, 130}, {440, 130}, {200, 350}, {440, 350}};
  const std::vector<Eigen::Vector3d> axes = {
      {1, 0, 0}, {0, 1, 0}, {1, -1, 0.2}, {-1, 0, 0}, {0, -1, 0}};
  const Eigen::Vector3d board_centre((rig.board.cols - 1) * rig.board.square_m / 2,
                                     (rig.board.rows - 1) * rig.board.square_m / 2, 0);
  std::vector<Rigid3> poses;
  auto add = [&](const CameraModel& camera, const Rigid3& left_from_camera,
                 const Eigen::Vector2d& q) {
    Eigen::Vector3d v;
    REQUIRE(camera.Unproject(q, &v));
    for (const Eigen::Vector3d& axis : axes) {
      const Eigen::Quaterniond rotation(Eigen::AngleAxisd(0.35, axis.normalized()));
      poses.push_back(left_from_camera *
                      Rigid3(rotation, 0.5 / v.z() * v - rotation * board_centre));
    }
  };
  add(rig.left, Rigid3(), {320, 240});
  for (const Eigen::Vector2d& q : corners) {
    add(rig.left, Rigid3(), q);
    add(rig.right, rig.right_from_left.Inverse(), q);
  }
  return poses;
}

// A 27-pose stereo session of the synthetic rig with 0.3 px corner noise, solved by `backend`.
// `stereo` false: the left camera alone.
ReferenceCalibration Solve(Backend backend, bool stereo = true) {
  const test::SyntheticRig rig;
  const std::vector<Rigid3> left_from_board = CornerCoveringPoses(rig);
  std::vector<Rigid3> right_from_board;
  for (const Rigid3& p : left_from_board) right_from_board.push_back(rig.right_from_left * p);
  std::vector<std::vector<ImageDetection>> detections = {
      test::SyntheticDetections(rig.left, left_from_board, rig.board, 0.3, 1, "left")};
  if (stereo)
    detections.push_back(
        test::SyntheticDetections(rig.right, right_from_board, rig.board, 0.3, 2, "right"));
  ReferenceCalibrationOptions options;
  options.backend = backend;
  return ReferenceCalibrator(options).CalibrateDetections(detections, rig.board);
}

// The centre and two opposite corners of the 640x480 imager, each at 10 m, 50 m and infinity.
const std::vector<Eigen::Vector2d> kPixels = {{319.5, 239.5}, {0, 0}, {639, 479}};
const std::vector<double> kRanges = {10.0, 50.0, kInfinity};

// python3-mrcal's view of CALDIR's models (tests/zhang/mrcal_model_check.py); the
// valid-intrinsics regions are compared with mrcal's for `region_uncertainty_factor`.
nlohmann::json RunMrcalCheck(const std::string& caldir, double region_uncertainty_factor = 1.0) {
  std::string pixels, ranges;
  for (const auto& q : kPixels)
    pixels += (pixels.empty() ? "" : ";") + std::to_string(q.x()) + "," + std::to_string(q.y());
  for (double r : kRanges) ranges += (ranges.empty() ? "" : ";") + std::to_string(r);
  const auto r =
      test::Run(std::string(STEREOCAL_PYTHON) + " " +
                test::SourcePath("tests/zhang/mrcal_model_check.py") + " " + caldir + " '" +
                pixels + "' '" + ranges + "' " + std::to_string(region_uncertainty_factor));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The JSON is the last line (python warnings, if any, come before it on stderr).
  const size_t end = r.output.find_last_not_of('\n');
  const size_t start = r.output.rfind('\n', end);
  return nlohmann::json::parse(r.output.substr(start == std::string::npos ? 0 : start + 1));
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("mrcal backend: python3-mrcal finds the solve in both models and agrees on uncertainty",
          "[zhang][mrcal]") {
  if (!HavePythonMrcal()) STEREOCAL_SKIP("python3-mrcal is not importable by " STEREOCAL_PYTHON);
  test::TempDir tmp("zhang-mrcal-model");
  const ReferenceCalibration result = Solve(Backend::kMrcal);
  WriteReferenceCalibration(tmp / "cal", result, false);
  const nlohmann::json mrcal = RunMrcalCheck(tmp / "cal");
  const nlohmann::json& residuals = result.calibration.info["residuals"];
  std::vector<ProjectionQuery> queries;
  for (int c = 0; c < 2; ++c)
    for (const auto& q : kPixels)
      for (double range : kRanges) queries.push_back({c, q, range});
  const std::vector<Eigen::Matrix2d> ours =
      ProjectionCovariance(result.problem, result.solution, queries);
  for (int c = 0; c < 2; ++c) {
    const nlohmann::json& m = mrcal[c == 0 ? "left" : "right"];
    INFO("camera " << c << ": " << m.dump());
    REQUIRE(m["has_optimization_inputs"] == true);
    CHECK(m["icam_intrinsics"] == c);
    CHECK(m["intrinsics_match"] == true);
    // mrcal's own residuals at the stored state are the backend's: the same problem.
    CHECK(m["rms_x_px"].get<double>() == Approx(residuals["backend_rms_px"].get<double>()));
    CHECK(m["rms_inlier_px"].get<double>() == Approx(residuals["rms_px"].get<double>()));
    CHECK(m["inliers"].get<int>() == residuals["points"].get<int>());
    // Re-solving from the stored state moves nothing: it is the optimum.
    CHECK(m["max_intrinsics_change"].get<double>() < 1e-6);
    CHECK(m["max_frames_change"].get<double>() < 1e-9);
    // The valid-intrinsics region is there and is the one mrcal-calibrate-cameras computes on
    // the same model (for this short session with mrcal's default threshold: empty, for both;
    // the next test makes it wider).
    CHECK(m["region_points"].get<int>() >= 0);
    CHECK(m["region_iou"].get<double>() > 0.9);
    const auto& theirs = m["uncertainty_px"];
    REQUIRE(theirs.size() == kPixels.size() * kRanges.size());
    for (size_t k = 0; k < theirs.size(); ++k) {
      const double suite = WorstDirectionStdev(ours[c * theirs.size() + k]);
      INFO("query " << k << ": suite " << suite << " px, mrcal " << theirs[k] << " px");
      CHECK(suite == Approx(theirs[k].get<double>()).epsilon(0.10));
    }
  }
}

TEST_CASE("mrcal backend, one camera: its model works with mrcal's uncertainty", "[zhang][mrcal]") {
  if (!HavePythonMrcal()) STEREOCAL_SKIP("python3-mrcal is not importable by " STEREOCAL_PYTHON);
  test::TempDir tmp("zhang-mrcal-mono");
  const ReferenceCalibration result = Solve(Backend::kMrcal, false);
  WriteReferenceCalibration(tmp / "cal", result, false);
  const nlohmann::json mrcal = RunMrcalCheck(tmp / "cal");
  CHECK_FALSE(mrcal.contains("right"));
  const nlohmann::json& m = mrcal["left"];
  INFO(m.dump());
  REQUIRE(m["has_optimization_inputs"] == true);
  CHECK(m["rms_x_px"].get<double>() ==
        Approx(result.calibration.info["residuals"]["backend_rms_px"].get<double>()));
  CHECK(m["max_intrinsics_change"].get<double>() < 1e-6);
  std::vector<ProjectionQuery> queries;
  for (const auto& q : kPixels)
    for (double range : kRanges) queries.push_back({0, q, range});
  const std::vector<Eigen::Matrix2d> ours =
      ProjectionCovariance(result.problem, result.solution, queries);
  REQUIRE(m["uncertainty_px"].size() == queries.size());
  for (size_t k = 0; k < queries.size(); ++k)
    CHECK(WorstDirectionStdev(ours[k]) ==
          Approx(m["uncertainty_px"][k].get<double>()).epsilon(0.1));
}

TEST_CASE("valid_intrinsics_region is the region mrcal computes from the same model",
          "[zhang][mrcal]") {
  if (!HavePythonMrcal()) STEREOCAL_SKIP("python3-mrcal is not importable by " STEREOCAL_PYTHON);
  test::TempDir tmp("zhang-mrcal-region");
  const ReferenceCalibration result = Solve(Backend::kMrcal);
  // With the uncertainty threshold at 1.5 sigma the region covers a good part of the imager and
  // both the uncertainty and the residual statistics bound it, so a difference in either shows
  // in its area rather than in a few boundary cells.
  ValidIntrinsicsRegionParameters wide;
  wide.uncertainty_factor = 1.5;
  Calibration cal = result.calibration;
  for (int c = 0; c < 2; ++c)
    cal.mrcal_solve[c].valid_intrinsics_region =
        ValidIntrinsicsRegion(result.problem, result.solution, c, wide);
  WriteCalDir(tmp / "cal", cal, false);
  const nlohmann::json mrcal = RunMrcalCheck(tmp / "cal", wide.uncertainty_factor);
  for (const char* name : {"left", "right"}) {
    const nlohmann::json& m = mrcal[name];
    INFO(name << ": " << m.dump());
    CHECK(m["region_fraction"].get<double>() > 0.1);
    CHECK(m["region_iou"].get<double>() > 0.9);
  }
}

TEST_CASE("Models with optimization_inputs survive ReadCalDir / WriteCalDir and convert",
          "[zhang][mrcal]") {
  test::TempDir tmp("zhang-mrcal-roundtrip");
  const ReferenceCalibration result = Solve(Backend::kMrcal);
  WriteReferenceCalibration(tmp / "cal", result, false);
  const Calibration cal = ReadCalDir(tmp / "cal");
  for (int c = 0; c < 2; ++c) {
    CHECK(cal.mrcal_solve[c].optimization_inputs ==
          result.calibration.mrcal_solve[c].optimization_inputs);
    CHECK(cal.mrcal_solve[c].icam_intrinsics == c);
  }
  WriteCalDir(tmp / "again", cal, false);
  CHECK(ReadMrcalCameraModel(tmp / "again/right.cameramodel").solve.optimization_inputs ==
        cal.mrcal_solve[1].optimization_inputs);
  ConvertOptions convert;
  convert.in = tmp / "cal";
  convert.out = tmp / "right.cameramodel";
  convert.camera = "right";
  ConvertCalibration(convert);
  const MrcalCameraModel right = ReadMrcalCameraModel(tmp / "right.cameramodel");
  CHECK(right.solve.icam_intrinsics == 1);
  CHECK(right.solve.optimization_inputs == cal.mrcal_solve[1].optimization_inputs);
  // Changed intrinsics (a self-calibration started from this one) no longer match the solve.
  Calibration changed = cal;
  changed.rig.left.intrinsics[0] += 1.0;
  WriteCalDir(tmp / "changed", changed, false);
  CHECK(ReadMrcalCameraModel(tmp / "changed/left.cameramodel").solve.Empty());
  CHECK_FALSE(ReadMrcalCameraModel(tmp / "changed/right.cameramodel").solve.Empty());
  CHECK(ReadText(tmp / "changed/left.cameramodel").find("# no optimization_inputs") !=
        std::string::npos);
}

TEST_CASE("A .cameramodel with optimization_inputs but no icam_intrinsics is refused",
          "[zhang][mrcal]") {
  test::TempDir tmp("zhang-mrcal-bad");
  const std::string path =
      test::WriteFile(tmp / "bad.cameramodel",
                      "{ 'lensmodel': 'LENSMODEL_PINHOLE', 'intrinsics': [500, 500, 320, 240],\n"
                      "  'extrinsics': [0, 0, 0, 0, 0, 0], 'imagersize': [640, 480],\n"
                      "  'optimization_inputs': b'P)h>@6aWAK' }\n");
  test::ExpectInputError([&] { ReadMrcalCameraModel(path); },
                         {path, "'optimization_inputs' needs 'icam_intrinsics'"});
}

TEST_CASE("opencv backend: the models have no optimization_inputs and say why", "[zhang][mrcal]") {
  test::TempDir tmp("zhang-opencv-model");
  WriteReferenceCalibration(tmp / "cal", Solve(Backend::kOpenCv), false);
  for (const char* name : {"left", "right"}) {
    const std::string path = tmp / (std::string("cal/") + name + ".cameramodel");
    CHECK(ReadMrcalCameraModel(path).solve.Empty());
    CHECK(ReadText(path).find("# no optimization_inputs") != std::string::npos);
  }
  if (!HavePythonMrcal()) STEREOCAL_SKIP("python3-mrcal is not importable by " STEREOCAL_PYTHON);
  const nlohmann::json mrcal = RunMrcalCheck(tmp / "cal");
  CHECK(mrcal["left"]["has_optimization_inputs"] == false);
  CHECK(mrcal["right"]["has_optimization_inputs"] == false);
}
