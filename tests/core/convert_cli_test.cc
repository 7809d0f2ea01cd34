// `stereocal convert` end to end: CALDIR -> opencv -> mrcal (and ROS) round trips through the CLI,
// and exit code 2 with the file named for every bad input.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/calibration_io.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::RunCli;
using stereocal::test::TempDir;
using stereocal::test::WriteFile;

namespace {

Calibration MakeCalibration() {
  // Fixed, non-round values (17 significant digits in use).
  Calibration cal;
  cal.rig.left = CameraModel(
      LensModel::kOpenCV8,
      {1238.3141592653589, 1239.2718281828459, 611.73205080756888, 512.41421356237310,
       -0.40123456789012345, 0.22987654321098765, 0.00112233445566778, -0.00087654321234567,
       -0.10101010101010101, 0.0123456789, -0.0234567891, 0.00345678912},
      1224, 1024);
  cal.rig.right =
      CameraModel(LensModel::kOpenCV8,
                  {1240.1010101010101, 1241.0202020202020, 615.30303030303030, 508.40404040404040,
                   -0.39, 0.21, 0.0012, -0.0009, -0.095, 0.011, -0.021, 0.0031},
                  1224, 1024);
  cal.rig.right_from_left =
      Rigid3(QuaternionFromRotationVector(Eigen::Vector3d(0.0123, -0.0456, 0.00789)),
             Eigen::Vector3d(-1.8012345678901234, 0.0123456789, -0.0234567891));
  cal.has_right = true;
  cal.info = {{"method", "test"}};
  return cal;
}

void RequireSame(const Calibration& a, const Calibration& b) {
  REQUIRE(a.has_right == b.has_right);
  for (const auto& [ca, cb] :
       {std::pair(&a.rig.left, &b.rig.left), std::pair(&a.rig.right, &b.rig.right)}) {
    REQUIRE(ca->lens == cb->lens);
    REQUIRE(ca->width == cb->width);
    for (size_t i = 0; i < ca->intrinsics.size(); ++i) {
      INFO(i << ": " << ca->intrinsics[i] << " vs " << cb->intrinsics[i]);
      REQUIRE(std::abs(ca->intrinsics[i] - cb->intrinsics[i]) <=
              1e-12 * std::abs(ca->intrinsics[i]));
    }
  }
  REQUIRE(RotationAngleBetween(a.rig.right_from_left.rotation, b.rig.right_from_left.rotation) <
          1e-12);
  REQUIRE((a.rig.right_from_left.translation - b.rig.right_from_left.translation).norm() < 1e-12);
}

}  // namespace

TEST_CASE("convert CALDIR to opencv to mrcal to CALDIR preserves the rig", "[integration][io]") {
  TempDir tmp("convert");
  const Calibration cal = MakeCalibration();
  WriteCalDir(tmp / "cal", cal, false);

  auto r = RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "rig.yml"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  RequireSame(cal, ReadOpenCvYaml(tmp / "rig.yml"));

  r = RunCli("convert --in " + (tmp / "rig.yml") + " --to mrcal --out " + (tmp / "mrcal"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(std::filesystem::exists(tmp / "mrcal/left.cameramodel"));
  REQUIRE(std::filesystem::exists(tmp / "mrcal/right.cameramodel"));
  Calibration from_mrcal;
  from_mrcal.rig.left = ReadMrcalCameraModel(tmp / "mrcal/left.cameramodel").camera;
  const MrcalCameraModel right = ReadMrcalCameraModel(tmp / "mrcal/right.cameramodel");
  from_mrcal.rig.right = right.camera;
  from_mrcal.rig.right_from_left = right.cam_from_ref;
  RequireSame(cal, from_mrcal);

  // The mrcal pair folder reads as a CALDIR (left + right .cameramodel) and converts back.
  r = RunCli("convert --in " + (tmp / "mrcal") + " --out " + (tmp / "cal2"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  RequireSame(cal, ReadCalDir(tmp / "cal2"));

  // Single cameras into one .cameramodel.
  r = RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "right.cameramodel") +
             " --camera right");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const MrcalCameraModel single = ReadMrcalCameraModel(tmp / "right.cameramodel");
  REQUIRE(single.camera.intrinsics == cal.rig.right.intrinsics);
}

TEST_CASE("convert to ROS and back", "[integration][io]") {
  TempDir tmp("convert");
  const Calibration cal = MakeCalibration();
  WriteCalDir(tmp / "cal", cal, false);
  auto r = RunCli("convert --in " + (tmp / "cal") + " --to ros --out " + (tmp / "ros"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = RunCli("convert --in " + (tmp / "ros") + " --out " + (tmp / "cal2"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  RequireSame(cal, ReadCalDir(tmp / "cal2"));  // rational_polynomial keeps OPENCV8
}

TEST_CASE("convert refuses to overwrite without --force", "[integration][io]") {
  TempDir tmp("convert");
  WriteCalDir(tmp / "cal", MakeCalibration(), false);
  REQUIRE(RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "o.yml")).exit_code == 0);
  auto r = RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "o.yml"));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("o.yml") && Catch::Contains("--force"));
  CHECK(RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "o.yml") + " --force")
            .exit_code == 0);
  r = RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "cal"));
  CHECK(r.exit_code == 2);
  // A stereo input into one .cameramodel needs --camera.
  r = RunCli("convert --in " + (tmp / "cal") + " --out " + (tmp / "x.cameramodel"));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--camera"));
}

TEST_CASE("convert exits 2 naming the file for bad input", "[integration][io]") {
  TempDir tmp("convert");
  const std::string good_model = R"({
    'lensmodel':  'LENSMODEL_OPENCV4',
    'intrinsics': [ 1200.5, 1201.25, 612, 511.5, -0.3, 0.1, 0.001, -0.002, ],
    'extrinsics': [ 0, 0, 0, 0, 0, 0 ],
    'imagersize': [ 1224, 1024 ],
}
)";
  WriteFile(tmp / "good.cameramodel", good_model);
  REQUIRE(RunCli("convert --in " + (tmp / "good.cameramodel") + " --out " + (tmp / "good.yml"))
              .exit_code == 0);

  struct Case {
    std::string file, text, expect;
  };
  const std::vector<Case> cases = {
      {"truncated.cameramodel", good_model.substr(0, 60), "truncated"},
      {"malformed.cameramodel", "{ 'lensmodel' 'x' }", "malformed"},
      {"unknown.cameramodel",
       std::string(good_model).replace(good_model.find("OPENCV4"), 7, "CAHVORE"),
       "LENSMODEL_CAHVORE"},
      {"count.cameramodel", std::string(good_model).replace(good_model.find("-0.002,"), 7, ""),
       "intrinsics"},
      {"missing.cameramodel",
       std::string(good_model).replace(good_model.find("'imagersize'"), 29, ""), "imagersize"},
      {"ros.yaml",
       "image_width: 10\nimage_height: 10\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 5, "
       "0, 1, 5, 0, 0, 1]\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, "
       "0]\n",
       "distortion_model"},
      {"kalibr.yaml",
       "cam0:\n  camera_model: pinhole\n  intrinsics: [1, 1, 5, 5]\n  distortion_model: "
       "equidistant\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [10, 10]\n",
       "equidistant"},
      {"opencv.yml",
       "%YAML:1.0\n---\nimage_size: [10, 10]\nD1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: "
       "d\n   data: [0, 0, 0, 0, 0]\n",
       "M1"},
      {"unknown.txt", "hello\n", "unknown calibration format"},
  };
  for (const Case& c : cases) {
    WriteFile(tmp / c.file, c.text);
    const auto r =
        RunCli("convert --in " + (tmp / c.file) + " --out " + (tmp / (c.file + ".out.yml")));
    INFO(c.file << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(tmp / c.file));
    CHECK_THAT(r.output, Catch::Contains(c.expect));
    CHECK(!std::filesystem::exists(tmp / (c.file + ".out.yml")));
  }
  const auto r = RunCli("convert --in " + (tmp / "nothing-here") + " --out " + (tmp / "o"));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("nothing-here") && Catch::Contains("does not exist"));
  CHECK(RunCli("convert --in " + (tmp / "good.cameramodel") + " --out " + (tmp / "o2") +
               " --to kalibr")
            .exit_code == 2);
}

TEST_CASE("convert reads OpenCV YAML written by cv2 and OpenCV's samples", "[integration][io]") {
  TempDir tmp("convert-opencv");
  const auto fx = stereocal::test::Run(
      std::string(STEREOCAL_PYTHON) + " " +
      stereocal::test::SourcePath("tests/core/io_python/opencv_fixtures.py") + " " + tmp.path());
  INFO(fx.output);
  REQUIRE(fx.exit_code == 0);
  // image_size as a numpy array (1x2 opencv-matrix).
  auto r = RunCli("convert --in " + (tmp / "size_1x2.yml") + " --out " + (tmp / "a"));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(ReadCalDir(tmp / "a").rig.left.width == 1224);
  // The calibration sample's layout: one camera, image_width/image_height.
  r = RunCli("convert --in " + (tmp / "calib_sample.yml") + " --out " + (tmp / "mono.cameramodel"));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(ReadMrcalCameraModel(tmp / "mono.cameramodel").camera.height == 1024);
  // No size (stereo_calib): exit 2 asking for --image-size; with it, T in mm is detected.
  r = RunCli("convert --in " + (tmp / "stereo_mm.yml") + " --out " + (tmp / "b"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output,
             Catch::Contains(tmp / "stereo_mm.yml") && Catch::Contains("--image-size WxH"));
  r = RunCli("convert --in " + (tmp / "stereo_mm.yml") + " --image-size 1224x1024 --out " +
             (tmp / "b"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Calibration b = ReadCalDir(tmp / "b");
  CHECK(b.rig.left.width == 1224);
  CHECK(b.rig.right_from_left.translation.x() == Approx(-1.8012));
  // A malformed --image-size is a usage error.
  CHECK(
      RunCli("convert --in " + (tmp / "stereo_mm.yml") + " --image-size 1224 --out " + (tmp / "c"))
          .exit_code == 2);
  // |T| = 3: metres or millimetres? exit 2 asking for --t-unit; with it, converted.
  r = RunCli("convert --in " + (tmp / "ambiguous.yml") + " --out " + (tmp / "d"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--t-unit m|mm"));
  r = RunCli("convert --in " + (tmp / "ambiguous.yml") + " --t-unit mm --out " + (tmp / "d"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(ReadCalDir(tmp / "d").rig.Baseline() == Approx(0.003));
  CHECK(RunCli("convert --in " + (tmp / "ambiguous.yml") + " --t-unit cm --out " + (tmp / "e"))
            .exit_code == 2);
}
