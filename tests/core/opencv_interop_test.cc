// OpenCV YAML written by other tools (Python's cv2.FileStorage, OpenCV's calibration and
// stereo_calib samples' layouts): the image size as a 1x2 / 2x1 opencv-matrix, image_width +
// image_height, no size at all (then --image-size), and T in millimetres or of ambiguous unit.
// The fixtures are written here by /usr/bin/python3 with cv2 (tests/core/io_python/).
// Eigen before opencv2/core/eigen.hpp.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <functional>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/calibration_io.h"
#include "core/error.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::InputErrorOf;
using stereocal::test::TempDir;

namespace {

// The values tests/core/io_python/opencv_fixtures.py writes.
const std::vector<double> kLeft = {1238.5, 1239.75, 611.25,  512.5, -0.39,
                                   0.21,   0.0012,  -0.0009, -0.095};
const std::vector<double> kRight = {1240.125, 1241.0, 615.5, 508.25, -0.4, 0.22, 0.001, -0.002};
const Eigen::Vector3d kTMetres(-1.8012, 0.0123, -0.0234);

// Writes the cv2 fixtures into a fresh folder.
class Fixtures {
 public:
  Fixtures() : dir_("opencv-interop") {
    const auto r =
        test::Run(std::string(STEREOCAL_PYTHON) + " " +
                  test::SourcePath("tests/core/io_python/opencv_fixtures.py") + " " + dir_.path());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  std::string operator/(const std::string& name) const { return dir_ / name; }

 private:
  TempDir dir_;
};

void RequireFixtureRig(const Calibration& cal, double t_tolerance = 1e-15) {
  REQUIRE(cal.has_right);
  CHECK(cal.rig.left.width == 1224);
  CHECK(cal.rig.left.height == 1024);
  CHECK(cal.rig.right.width == 1224);
  CHECK(cal.rig.left.lens == LensModel::kOpenCV5);
  CHECK(cal.rig.right.lens == LensModel::kOpenCV4);
  CHECK(cal.rig.left.intrinsics == kLeft);
  CHECK(cal.rig.right.intrinsics == kRight);
  INFO("T = " << cal.rig.right_from_left.translation.transpose());
  CHECK((cal.rig.right_from_left.translation - kTMetres).norm() <= t_tolerance);
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0.0123, -0.0456, 0.00789), R);
  Eigen::Matrix3d Re;
  cv::cv2eigen(R, Re);
  CHECK((cal.rig.right_from_left.RotationMatrix() - Re).norm() < 1e-12);
}

}  // namespace

TEST_CASE("OpenCV YAML: image_size as a 1x2 or 2x1 opencv-matrix (cv2 numpy array)",
          "[unit][io][opencv]") {
  const Fixtures fx;
  RequireFixtureRig(ReadOpenCvYaml(fx / "size_1x2.yml"));
  RequireFixtureRig(ReadOpenCvYaml(fx / "size_2x1.yml"));
  RequireFixtureRig(ReadAnyCalibration(fx / "size_1x2.yml"));
  // --image-size agreeing with the file is accepted; disagreeing is an error naming both.
  OpenCvReadOptions same;
  same.image_width = 1224;
  same.image_height = 1024;
  RequireFixtureRig(ReadOpenCvYaml(fx / "size_1x2.yml", same));
  OpenCvReadOptions other = same;
  other.image_width = 640;
  const std::string msg = InputErrorOf([&] { ReadOpenCvYaml(fx / "size_1x2.yml", other); });
  CHECK_THAT(msg, Catch::Contains("1224x1024") && Catch::Contains("--image-size 640x1024"));
}

TEST_CASE("OpenCV YAML: the calibration sample's image_width/image_height and camera_matrix",
          "[unit][io][opencv]") {
  const Fixtures fx;
  const Calibration cal = ReadOpenCvYaml(fx / "calib_sample.yml");
  CHECK_FALSE(cal.has_right);
  CHECK(cal.rig.left.width == 1224);
  CHECK(cal.rig.left.height == 1024);
  CHECK(cal.rig.left.intrinsics == kLeft);
  CHECK(DetectCalFormat(fx / "calib_sample.yml") == CalFormat::kOpenCv);
}

TEST_CASE("OpenCV YAML without a size needs --image-size; T in millimetres is detected",
          "[unit][io][opencv]") {
  const Fixtures fx;
  const std::string path = fx / "stereo_mm.yml";
  const std::string msg = InputErrorOf([&] { ReadOpenCvYaml(path); });
  CHECK_THAT(msg, Catch::Contains(path) && Catch::Contains("no image size") &&
                      Catch::Contains("--image-size WxH"));
  OpenCvReadOptions o;
  o.image_width = 1224;
  o.image_height = 1024;
  // |T| = 1801 > 5: millimetres, divided by 1000 (one rounding).
  RequireFixtureRig(ReadOpenCvYaml(path, o), 1e-15);
  // Stating the unit gives the same; stating metres takes the numbers as they are.
  o.t_unit = "mm";
  RequireFixtureRig(ReadOpenCvYaml(path, o), 1e-15);
  o.t_unit = "m";
  CHECK(ReadOpenCvYaml(path, o).rig.right_from_left.translation.x() == Approx(-1801.2));
}

TEST_CASE("OpenCV YAML: a baseline between 2 and 5 needs --t-unit", "[unit][io][opencv]") {
  const Fixtures fx;
  const std::string path = fx / "ambiguous.yml";
  const std::string msg = InputErrorOf([&] { ReadOpenCvYaml(path); });
  CHECK_THAT(msg, Catch::Contains(path) && Catch::Contains("--t-unit m|mm"));
  OpenCvReadOptions o;
  o.t_unit = "m";
  CHECK(ReadOpenCvYaml(path, o).rig.Baseline() == 3.0);
  o.t_unit = "mm";
  CHECK(ReadOpenCvYaml(path, o).rig.Baseline() == Approx(0.003));
  o.t_unit = "cm";
  CHECK_THROWS_AS(ReadOpenCvYaml(path, o), InputError);
}

TEST_CASE("OpenCV YAML we write says T_unit m, so any baseline reads back", "[unit][io][opencv]") {
  TempDir tmp("opencv-interop");
  Calibration cal;
  cal.rig.left = CameraModel(LensModel::kOpenCV5, kLeft, 1224, 1024);
  cal.rig.right = CameraModel(LensModel::kOpenCV4, kRight, 1224, 1024);
  cal.rig.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-3.5, 0, 0));
  WriteOpenCvYaml(tmp / "wide.yml", cal, false);
  CHECK(ReadOpenCvYaml(tmp / "wide.yml").rig.Baseline() == 3.5);
  // OpenCV itself reads the key as a string (and ignores it otherwise).
  cv::FileStorage fs(tmp / "wide.yml", cv::FileStorage::READ);
  CHECK(static_cast<std::string>(fs["T_unit"]) == "m");
}
