// Calibration files: round trips of every format, cross-checks against libmrcal, python3-mrcal,
// OpenCV (FileStorage, stereoRectify) and yaml-cpp, the CALDIR contract, and bad input.
#include "core/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "core/error.h"
#include "core/lens_models.h"
#include "tests/core/lens_sample.h"
#include "tests/test_util.h"

// After Eigen.
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

extern "C" {
#include <mrcal/mrcal.h>
}

using namespace stereocal;
using stereocal::test::InputErrorOf;
using stereocal::test::TempDir;
using stereocal::test::WriteFile;

namespace {

const std::vector<LensModel> kModels = test::RegisteredModels();
using test::RandomCamera;

Rigid3 RandomRightFromLeft(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d r(0.02 * u(rng), 0.05 * u(rng), 0.01 * u(rng));
  const Eigen::Vector3d t(-1.8 + 0.1 * u(rng), 0.02 * u(rng), 0.03 * u(rng));
  return Rigid3(QuaternionFromRotationVector(r), t);
}

Calibration RandomCalibration(LensModel left_lens, LensModel right_lens, std::mt19937& rng) {
  Calibration cal;
  cal.rig.left = RandomCamera(left_lens, rng);
  cal.rig.right = RandomCamera(right_lens, rng);
  cal.rig.right_from_left = RandomRightFromLeft(rng);
  cal.has_right = true;
  return cal;
}

void RequireRelClose(double a, double b, double rel, const std::string& what) {
  INFO(what << ": " << a << " vs " << b);
  REQUIRE(std::abs(a - b) <= rel * std::max({1.0, std::abs(a), std::abs(b)}));
}

// Same lens model and values to `rel` (relative, floored at 1 in magnitude).
void RequireSameCamera(const CameraModel& a, const CameraModel& b, double rel = 1e-12) {
  REQUIRE(a.lens == b.lens);
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  REQUIRE(a.intrinsics.size() == b.intrinsics.size());
  for (size_t i = 0; i < a.intrinsics.size(); ++i) {
    RequireRelClose(a.intrinsics[i], b.intrinsics[i], rel,
                    IntrinsicName(a.lens, static_cast<int>(i)));
  }
}

// Intrinsics equal after padding the shorter distortion with zeros (formats without PINHOLE or
// OPENCV4 store those as plumb_bob with zeros).
void RequireSameProjection(const CameraModel& a, const CameraModel& b, double rel = 1e-12) {
  std::vector<double> pa = a.intrinsics, pb = b.intrinsics;
  const size_t n = std::max(pa.size(), pb.size());
  pa.resize(n, 0.0);
  pb.resize(n, 0.0);
  for (size_t i = 0; i < n; ++i)
    RequireRelClose(pa[i], pb[i], rel, "intrinsic " + std::to_string(i));
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
}

void RequireSamePose(const Rigid3& a, const Rigid3& b, double tol = 1e-12) {
  INFO("rotation angle between " << RotationAngleBetween(a.rotation, b.rotation));
  REQUIRE(RotationAngleBetween(a.rotation, b.rotation) <= tol);
  for (int i = 0; i < 3; ++i)
    RequireRelClose(a.translation[i], b.translation[i], tol, "translation");
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Eigen::Vector3d PointInView(const CameraModel& cam, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(0, cam.width), uy(0, cam.height), uz(2, 100);
  for (;;) {
    Eigen::Vector3d v;
    if (cam.Unproject(Eigen::Vector2d(ux(rng), uy(rng)), &v)) return v * uz(rng);
  }
}

// Lines "key v1 v2 ..." of a python helper's output.
std::map<std::string, std::vector<std::vector<std::string>>> ParseKeyed(const std::string& out) {
  std::map<std::string, std::vector<std::vector<std::string>>> m;
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream w(line);
    std::string key, v;
    w >> key;
    std::vector<std::string> values;
    while (w >> v) values.push_back(v);
    m[key].push_back(values);
  }
  return m;
}

std::vector<double> ToDoubles(const std::vector<std::string>& v) {
  std::vector<double> out;
  for (const auto& s : v) out.push_back(std::stod(s));
  return out;
}

std::string Python() { return STEREOCAL_PYTHON; }
std::string Helper(const std::string& name) {
  return stereocal::test::SourcePath("tests/core/io_python/" + name);
}

}  // namespace

// --- mrcal .cameramodel ------------------------------------------------------------------------

TEST_CASE("cameramodel round trip is exact for every lens model", "[unit][io]") {
  std::mt19937 rng(1);
  TempDir dir("io");
  for (LensModel lens : kModels) {
    for (int trial = 0; trial < 5; ++trial) {
      const CameraModel cam = RandomCamera(lens, rng);
      const Rigid3 cam_from_ref = RandomRightFromLeft(rng);
      const std::string path =
          dir / ("m" + std::to_string(trial) + LensModelName(lens) + ".cameramodel");
      WriteMrcalCameraModel(path, cam, cam_from_ref, false);
      const MrcalCameraModel back = ReadMrcalCameraModel(path);
      RequireSameCamera(cam, back.camera, 1e-15);
      double rt_a[6], rt_b[6];
      cam_from_ref.ToRt(rt_a);
      back.cam_from_ref.ToRt(rt_b);
      for (int i = 0; i < 6; ++i) RequireRelClose(rt_a[i], rt_b[i], 1e-12, "rt");
      RequireSamePose(cam_from_ref, back.cam_from_ref);
    }
  }
}

TEST_CASE("cameramodel writer refuses to overwrite without force", "[unit][io]") {
  std::mt19937 rng(2);
  TempDir dir("io");
  const CameraModel cam = RandomCamera(LensModel::kOpenCV5, rng);
  const std::string path = dir / "a.cameramodel";
  WriteMrcalCameraModel(path, cam, Rigid3(), false);
  const std::string msg = InputErrorOf([&] { WriteMrcalCameraModel(path, cam, Rigid3(), false); });
  CHECK_THAT(msg, Catch::Contains(path));
  CHECK_THAT(msg, Catch::Contains("--force"));
  const CameraModel other = RandomCamera(LensModel::kOpenCV8, rng);
  WriteMrcalCameraModel(path, other, Rigid3(), true);
  RequireSameCamera(other, ReadMrcalCameraModel(path).camera);
}

TEST_CASE("libmrcal reads our cameramodel and projects identically", "[unit][io]") {
  std::mt19937 rng(3);
  TempDir dir("io");
  for (LensModel lens : kModels) {
    const CameraModel cam = RandomCamera(lens, rng);
    const Rigid3 cam_from_ref = RandomRightFromLeft(rng);
    const std::string path = dir / (LensModelName(lens) + ".cameramodel");
    WriteMrcalCameraModel(path, cam, cam_from_ref, false);

    mrcal_cameramodel_t* m = mrcal_read_cameramodel_file(path.c_str());
    REQUIRE(m != nullptr);
    mrcal_lensmodel_t expected;
    REQUIRE(mrcal_lensmodel_from_name(&expected, LensModelName(lens).c_str()));
    CHECK(m->lensmodel.type == expected.type);
    CHECK(m->imagersize[0] == static_cast<unsigned>(cam.width));
    CHECK(m->imagersize[1] == static_cast<unsigned>(cam.height));
    for (int i = 0; i < NumIntrinsics(lens); ++i) {
      RequireRelClose(m->intrinsics[i], cam.intrinsics[i], 1e-12, IntrinsicName(lens, i));
    }
    double rt[6];
    cam_from_ref.ToRt(rt);
    for (int i = 0; i < 6; ++i) RequireRelClose(m->rt_cam_ref[i], rt[i], 1e-12, "rt_cam_ref");

    double max_diff = 0;
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d p = PointInView(cam, rng);
      mrcal_point3_t mp;
      for (int i = 0; i < 3; ++i) mp.xyz[i] = p[i];
      mrcal_point2_t mq;
      REQUIRE(mrcal_project(&mq, nullptr, nullptr, &mp, 1, &m->lensmodel, m->intrinsics));
      Eigen::Vector2d q;
      REQUIRE(cam.Project(p, &q));
      max_diff = std::max(max_diff, (q - Eigen::Vector2d(mq.x, mq.y)).norm());
    }
    INFO(LensModelName(lens) << " max |q_ours - q_mrcal| = " << max_diff);
    CHECK(max_diff < 1e-9);
    mrcal_free_cameramodel(&m);
  }
}

TEST_CASE("libmrcal parses our number formatting in its edge cases", "[unit][io]") {
  // %.17g writes -0, 1e-05, 1.0000000000000001e+300 and integers without a point; mrcal's parser
  // must take them all.
  TempDir dir("io");
  const CameraModel cam(LensModel::kOpenCV5,
                        {1000, 1000.0000000000001, 600, 500, -0.0, 1e-05, 1e-300,
                         -2.2250738585072014e-308, 1.0000000000000001e+30},
                        1224, 1024);
  const double rt[6] = {-0.0, 1e-17, 0, -1.8, 1e-05, 3.0000000000000004};
  const std::string path = dir / "edge.cameramodel";
  WriteMrcalCameraModel(path, cam, Rigid3::FromRt(rt), false);
  mrcal_cameramodel_t* m = mrcal_read_cameramodel_file(path.c_str());
  REQUIRE(m != nullptr);
  for (int i = 0; i < 9; ++i) CHECK(m->intrinsics[i] == cam.intrinsics[i]);
  CHECK(m->rt_cam_ref[4] == 1e-05);
  CHECK(m->rt_cam_ref[5] == 3.0000000000000004);
  mrcal_free_cameramodel(&m);
  const MrcalCameraModel back = ReadMrcalCameraModel(path);
  CHECK(back.camera.intrinsics == cam.intrinsics);
  CHECK(std::signbit(back.camera.intrinsics[4]));
}

TEST_CASE("python3-mrcal loads our cameramodel and projects identically", "[unit][io][python]") {
  std::mt19937 rng(4);
  TempDir dir("io");
  for (LensModel lens : kModels) {
    const CameraModel cam = RandomCamera(lens, rng);
    const Rigid3 cam_from_ref = RandomRightFromLeft(rng);
    const std::string path = dir / (LensModelName(lens) + ".cameramodel");
    WriteMrcalCameraModel(path, cam, cam_from_ref, false);
    std::vector<Eigen::Vector3d> points;
    {
      std::ofstream pf(dir / "points.txt");
      pf.precision(17);
      for (int k = 0; k < 20; ++k) {
        points.push_back(PointInView(cam, rng));
        pf << points.back().x() << " " << points.back().y() << " " << points.back().z() << "\n";
      }
    }
    const auto r = stereocal::test::Run(Python() + " " + Helper("mrcal_project.py") + " " + path +
                                        " " + (dir / "points.txt"));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    auto out = ParseKeyed(r.output);
    REQUIRE(out["lensmodel"].at(0).at(0) == LensModelName(lens));
    REQUIRE(out["imagersize"].at(0) ==
            std::vector<std::string>{std::to_string(cam.width), std::to_string(cam.height)});
    const std::vector<double> intr = ToDoubles(out["intrinsics"].at(0));
    REQUIRE(intr.size() == cam.intrinsics.size());
    for (size_t i = 0; i < intr.size(); ++i)
      RequireRelClose(intr[i], cam.intrinsics[i], 1e-12, "intrinsics");
    const std::vector<double> rt = ToDoubles(out["extrinsics"].at(0));
    double rt_ours[6];
    cam_from_ref.ToRt(rt_ours);
    REQUIRE(rt.size() == 6);
    for (int i = 0; i < 6; ++i) RequireRelClose(rt[i], rt_ours[i], 1e-12, "extrinsics");
    REQUIRE(out["q"].size() == points.size());
    double max_diff = 0;
    for (size_t k = 0; k < points.size(); ++k) {
      const std::vector<double> qp = ToDoubles(out["q"][k]);
      Eigen::Vector2d q;
      REQUIRE(cam.Project(points[k], &q));
      max_diff = std::max(max_diff, (q - Eigen::Vector2d(qp[0], qp[1])).norm());
    }
    INFO(LensModelName(lens) << " max |q_ours - q_python_mrcal| = " << max_diff);
    CHECK(max_diff < 1e-9);
  }
}

TEST_CASE("a cameramodel written by python3-mrcal reads back with mrcal's values",
          "[unit][io][python]") {
  std::mt19937 rng(5);
  TempDir dir("io");
  for (LensModel lens : kModels) {
    const CameraModel cam = RandomCamera(lens, rng);
    double rt[6];
    RandomRightFromLeft(rng).ToRt(rt);
    const std::string path = dir / ("py-" + LensModelName(lens) + ".cameramodel");
    std::ostringstream cmd;
    cmd.precision(17);
    cmd << Python() << " " << Helper("mrcal_write.py") << " " << path << " " << LensModelName(lens)
        << " " << cam.width << " " << cam.height;
    for (double v : rt) cmd << " " << v;
    for (double v : cam.intrinsics) cmd << " " << v;
    const auto r = stereocal::test::Run(cmd.str());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    auto out = ParseKeyed(r.output);
    // mrcal writes 10 significant digits; what python3-mrcal reads back from its own file is the
    // reference, and our reader must give exactly the same doubles.
    const std::vector<double> intr = ToDoubles(out["intrinsics"].at(0));
    const std::vector<double> ext = ToDoubles(out["extrinsics"].at(0));
    const MrcalCameraModel back = ReadMrcalCameraModel(path);
    REQUIRE(back.camera.lens == lens);
    REQUIRE(back.camera.width == cam.width);
    REQUIRE(back.camera.height == cam.height);
    REQUIRE(back.camera.intrinsics == intr);
    double rt_back[6];
    back.cam_from_ref.ToRt(rt_back);
    for (int i = 0; i < 6; ++i) RequireRelClose(rt_back[i], ext[i], 1e-12, "extrinsics");
    // And those agree with the values we asked mrcal to write, to its 10 digits.
    for (size_t i = 0; i < intr.size(); ++i)
      RequireRelClose(intr[i], cam.intrinsics[i], 1e-9, "intrinsics");
  }
}

// --- bad .cameramodel input ------------------------------------------------------------------

namespace {
const char* kGoodModel = R"({
    'lensmodel':  'LENSMODEL_OPENCV4',
    # comment
    'intrinsics': [ 1200.5, 1201.25, 612, 511.5, -0.3, 0.1, 0.001, -0.002, ],
    'extrinsics': [ 0, 0, 0, 0, 0, 0 ],
    'imagersize': [ 1224, 1024 ],
}
)";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  REQUIRE(p != std::string::npos);
  return s.replace(p, from.size(), to);
}
}  // namespace

TEST_CASE("hand-written cameramodel parses", "[unit][io]") {
  TempDir dir("io");
  const std::string path = dir / "good.cameramodel";
  WriteFile(path, kGoodModel);
  const MrcalCameraModel m = ReadMrcalCameraModel(path);
  CHECK(m.camera.lens == LensModel::kOpenCV4);
  CHECK(m.camera.intrinsics ==
        std::vector<double>{1200.5, 1201.25, 612, 511.5, -0.3, 0.1, 0.001, -0.002});
  CHECK(m.camera.width == 1224);
  CHECK(m.camera.height == 1024);
  // libmrcal agrees that the hand-written file is valid (so the bad cases below are bad only by
  // their edit).
  mrcal_cameramodel_t* mm = mrcal_read_cameramodel_file(path.c_str());
  REQUIRE(mm != nullptr);
  mrcal_free_cameramodel(&mm);
}

TEST_CASE("bad cameramodel files give errors naming the file and the problem", "[unit][io]") {
  TempDir dir("io");
  struct Case {
    std::string name, text, expect;
  };
  const std::string good = kGoodModel;
  const std::vector<Case> cases = {
      {"truncated", good.substr(0, good.find("'extrinsics'") + 20), "truncated"},
      {"truncated_early", good.substr(0, 30), "truncated"},
      {"empty", "", "empty"},
      {"malformed", Replace(good, "'intrinsics':", "'intrinsics' ="), "malformed"},
      {"garbage", "this is not a model", "malformed"},
      {"unknown_lens", Replace(good, "LENSMODEL_OPENCV4", "LENSMODEL_CAHVOR"), "LENSMODEL_CAHVOR"},
      {"wrong_count", Replace(good, "-0.002, ]", "]"), "intrinsics"},
      {"missing_key", Replace(good, "'imagersize': [ 1224, 1024 ],", ""),
       "missing key 'imagersize'"},
      {"nan", Replace(good, "1201.25", "nan"), "not finite"},
      {"inf", Replace(good, "1201.25", "1e999"), "not finite"},
      {"bad_size", Replace(good, "[ 1224, 1024 ]", "[ 1224.5, 1024 ]"), "imagersize"},
      {"short_extrinsics", Replace(good, "0, 0, 0, 0, 0, 0", "0, 0, 0"), "extrinsics"},
      {"not_dict", "[1, 2, 3]", "dict"},
      {"trailing", good + "}", "after"},
  };
  for (const Case& c : cases) {
    const std::string path = dir / (c.name + ".cameramodel");
    WriteFile(path, c.text);
    const std::string msg = InputErrorOf([&] { ReadMrcalCameraModel(path); });
    INFO(c.name << ": " << msg);
    CHECK_THAT(msg, Catch::Contains(path));
    CHECK_THAT(msg, Catch::Contains(c.expect));
  }
  const std::string missing = dir / "does-not-exist.cameramodel";
  CHECK_THAT(InputErrorOf([&] { ReadMrcalCameraModel(missing); }),
             Catch::Contains("does not exist"));
}

// --- OpenCV YAML --------------------------------------------------------------------------------

TEST_CASE("OpenCV YAML round trip and FileStorage contents", "[unit][io]") {
  std::mt19937 rng(6);
  TempDir dir("io");
  for (LensModel lens : kModels) {
    const Calibration cal = RandomCalibration(lens, lens, rng);
    const std::string path = dir / (LensModelName(lens) + ".yml");
    WriteOpenCvYaml(path, cal, false);
    REQUIRE(ReadText(path).rfind("%YAML:1.0", 0) == 0);

    const Calibration back = ReadOpenCvYaml(path);
    REQUIRE(back.has_right);
    RequireSameCamera(cal.rig.left, back.rig.left);
    RequireSameCamera(cal.rig.right, back.rig.right);
    RequireSamePose(cal.rig.right_from_left, back.rig.right_from_left);

    // Independent reading with OpenCV.
    cv::FileStorage fs(path, cv::FileStorage::READ);
    REQUIRE(fs.isOpened());
    auto mat = [&](const char* key, int rows, int cols) {
      cv::Mat m;
      fs[key] >> m;
      INFO(key);
      REQUIRE(m.rows == rows);
      REQUIRE(m.cols == cols);
      REQUIRE(m.type() == CV_64F);
      return m;
    };
    const int nd = std::max(4, NumIntrinsics(lens) - 4);
    const cv::Mat M1 = mat("M1", 3, 3), D1 = mat("D1", 1, nd), M2 = mat("M2", 3, 3),
                  D2 = mat("D2", 1, nd), R = mat("R", 3, 3), T = mat("T", 3, 1), E = mat("E", 3, 3),
                  F = mat("F", 3, 3), R1 = mat("R1", 3, 3), R2 = mat("R2", 3, 3),
                  P1 = mat("P1", 3, 4), P2 = mat("P2", 3, 4), Q = mat("Q", 4, 4);
    std::vector<int> size;
    fs["image_size"] >> size;
    REQUIRE(size == std::vector<int>{cal.rig.left.width, cal.rig.left.height});
    CHECK(M1.at<double>(0, 0) == cal.rig.left.fx());
    CHECK(M2.at<double>(1, 2) == cal.rig.right.cy());
    CHECK(T.at<double>(0) == cal.rig.right_from_left.translation.x());
    for (int i = 4; i < NumIntrinsics(lens); ++i)
      CHECK(D1.at<double>(i - 4) == cal.rig.left.intrinsics[i]);

    // The rectification equals cv::stereoRectify on the same values, computed here.
    cv::Mat r1, r2, p1, p2, q;
    cv::stereoRectify(M1, D1, M2, D2, cv::Size(size[0], size[1]), R, T, r1, r2, p1, p2, q,
                      cv::CALIB_ZERO_DISPARITY, 0);
    CHECK(cv::norm(r1, R1, cv::NORM_INF) < 1e-12);
    CHECK(cv::norm(r2, R2, cv::NORM_INF) < 1e-12);
    CHECK(cv::norm(p1, P1, cv::NORM_INF) < 1e-9);
    CHECK(cv::norm(p2, P2, cv::NORM_INF) < 1e-9);
    CHECK(cv::norm(q, Q, cv::NORM_INF) < 1e-9);

    // E and F satisfy the epipolar constraint on a projected 3D point (pinhole part, i.e.
    // undistorted pixels) and E = [T]x R.
    Eigen::Matrix3d e_ours, f_ours, k1, k2;
    cv::cv2eigen(E, e_ours);
    cv::cv2eigen(F, f_ours);
    cv::cv2eigen(M1, k1);
    cv::cv2eigen(M2, k2);
    for (int k = 0; k < 10; ++k) {
      const Eigen::Vector3d p_left = PointInView(cal.rig.left, rng);
      const Eigen::Vector3d p_right = cal.rig.right_from_left * p_left;
      const Eigen::Vector3d x1 = p_left / p_left.z(), x2 = p_right / p_right.z();
      CHECK(std::abs(x2.dot(e_ours * x1)) < 1e-12);
      const Eigen::Vector3d u1 = k1 * x1, u2 = k2 * x2;
      // F is scaled to F(2,2) = 1; compare with the scale of the pixel products.
      CHECK(std::abs(u2.dot(f_ours * u1)) < 1e-9 * f_ours.norm() * u1.norm() * u2.norm());
    }
    CHECK(std::abs(F.at<double>(2, 2) - 1.0) < 1e-15);
  }
}

TEST_CASE("OpenCV YAML of a single camera has M1 D1 only", "[unit][io]") {
  std::mt19937 rng(7);
  TempDir dir("io");
  Calibration cal;
  cal.rig.left = RandomCamera(LensModel::kOpenCV8, rng);
  cal.has_right = false;
  const std::string path = dir / "mono.yml";
  WriteOpenCvYaml(path, cal, false);
  cv::FileStorage fs(path, cv::FileStorage::READ);
  REQUIRE(fs.isOpened());
  CHECK(!fs["M1"].empty());
  CHECK(!fs["D1"].empty());
  CHECK(fs["M2"].empty());
  CHECK(fs["R"].empty());
  const Calibration back = ReadOpenCvYaml(path);
  CHECK(!back.has_right);
  RequireSameCamera(cal.rig.left, back.rig.left);
}

TEST_CASE("OpenCV YAML written by FileStorage directly is read", "[unit][io]") {
  // A file in the stereo_calib sample's layout, written by OpenCV rather than by us.
  TempDir dir("io");
  const std::string path = dir / "sample.yml";
  cv::Mat M1 = (cv::Mat_<double>(3, 3) << 1000, 0, 600, 0, 1001, 500, 0, 0, 1);
  cv::Mat D1 = (cv::Mat_<double>(1, 5) << -0.3, 0.1, 0.001, 0.002, -0.01);
  cv::Mat D2 = (cv::Mat_<double>(8, 1) << -0.3, 0.1, 0.001, 0.002, -0.01, 0.001, 0.002, 0.003);
  cv::Mat rvec = (cv::Mat_<double>(3, 1) << 0.01, -0.02, 0.005), R;
  cv::Rodrigues(rvec, R);
  cv::Mat T = (cv::Mat_<double>(3, 1) << -1.8, 0.01, 0.02);
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "M1" << M1 << "D1" << D1 << "M2" << M1 << "D2" << D2 << "R" << R << "T" << T
       << "image_size" << cv::Size(1224, 1024);
  }
  const Calibration cal = ReadOpenCvYaml(path);
  CHECK(cal.rig.left.lens == LensModel::kOpenCV5);
  CHECK(cal.rig.right.lens == LensModel::kOpenCV8);
  CHECK(cal.rig.right.intrinsics[11] == 0.003);
  Eigen::Matrix3d Re;
  cv::cv2eigen(R, Re);
  CHECK((cal.rig.right_from_left.RotationMatrix() - Re).norm() < 1e-14);
  CHECK(cal.rig.right_from_left.translation.x() == -1.8);
}

TEST_CASE("bad OpenCV YAML gives errors naming the file", "[unit][io]") {
  TempDir dir("io");
  auto write_fs = [&](const std::string& name, const std::function<void(cv::FileStorage&)>& body) {
    const std::string path = dir / name;
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    body(fs);
    return path;
  };
  const cv::Mat M = (cv::Mat_<double>(3, 3) << 1000, 0, 600, 0, 1001, 500, 0, 0, 1);
  const cv::Mat D14 = cv::Mat::zeros(1, 14, CV_64F);
  const cv::Mat D5 = cv::Mat::zeros(1, 5, CV_64F);
  struct Case {
    std::string path, expect;
  };
  const std::vector<Case> cases = {
      {write_fs("d14.yml",
                [&](cv::FileStorage& fs) {
                  fs << "image_size" << cv::Size(10, 10) << "M1" << M << "D1" << D14;
                }),
       "14 coefficients; stereocal supports " + SupportedDistortionCounts()},
      {write_fs("nosize.yml", [&](cv::FileStorage& fs) { fs << "M1" << M << "D1" << D5; }),
       "image_size"},
      {write_fs("nom1.yml",
                [&](cv::FileStorage& fs) { fs << "image_size" << cv::Size(10, 10) << "D1" << D5; }),
       "missing 'M1'"},
      {write_fs("nod1.yml",
                [&](cv::FileStorage& fs) { fs << "image_size" << cv::Size(10, 10) << "M1" << M; }),
       "missing 'D1'"},
      {write_fs("nort.yml",
                [&](cv::FileStorage& fs) {
                  fs << "image_size" << cv::Size(10, 10) << "M1" << M << "D1" << D5 << "M2" << M
                     << "D2" << D5;
                }),
       "'R'"},
  };
  for (const Case& c : cases) {
    const std::string msg = InputErrorOf([&] { ReadOpenCvYaml(c.path); });
    INFO(msg);
    CHECK_THAT(msg, Catch::Contains(c.path));
    CHECK_THAT(msg, Catch::Contains(c.expect));
  }
  const std::string broken = dir / "broken.yml";
  WriteFile(broken, "%YAML:1.0\nM1: !!opencv-matrix\n   rows: 3\n   cols: [3\n");
  CHECK_THAT(InputErrorOf([&] { ReadOpenCvYaml(broken); }), Catch::Contains(broken));
}

// --- ROS camera_info
// ------------------------------------------------------------------------------

TEST_CASE("ROS camera_info round trip, fields and stereo pair", "[unit][io]") {
  std::mt19937 rng(8);
  TempDir dir("io");
  for (LensModel lens : kModels) {
    const Calibration cal = RandomCalibration(lens, lens, rng);
    const std::string left = dir / (LensModelName(lens) + "-left.yaml");
    const std::string right = dir / (LensModelName(lens) + "-right.yaml");
    WriteRosCameraInfo(left, right, cal, false);

    // Independent parse with yaml-cpp.
    const YAML::Node y = YAML::LoadFile(left);
    CHECK(y["image_width"].as<int>() == cal.rig.left.width);
    CHECK(y["image_height"].as<int>() == cal.rig.left.height);
    CHECK(y["camera_name"].as<std::string>() == "left");
    CHECK(y["camera_matrix"]["rows"].as<int>() == 3);
    CHECK(y["camera_matrix"]["data"][0].as<double>() == cal.rig.left.fx());
    CHECK(y["camera_matrix"]["data"][5].as<double>() == cal.rig.left.cy());
    const bool rational = lens == LensModel::kOpenCV8;
    CHECK(y["distortion_model"].as<std::string>() ==
          (rational ? "rational_polynomial" : "plumb_bob"));
    CHECK(y["distortion_coefficients"]["data"].size() == (rational ? 8u : 5u));
    CHECK(y["rectification_matrix"]["data"].size() == 9u);
    CHECK(y["projection_matrix"]["data"].size() == 12u);

    // R/P are the rectification of the pair (cv::stereoRectify here on the same values).
    cv::Mat M1, M2, D1, D2, R, T;
    cv::eigen2cv(cal.rig.left.K(), M1);
    cv::eigen2cv(cal.rig.right.K(), M2);
    D1 = cv::Mat(cal.rig.left.Distortion(), true);
    D2 = cv::Mat(cal.rig.right.Distortion(), true);
    cv::eigen2cv(cal.rig.right_from_left.RotationMatrix(), R);
    cv::eigen2cv(cal.rig.right_from_left.translation, T);
    cv::Mat r1, r2, p1, p2, q;
    cv::stereoRectify(M1, D1.empty() ? cv::Mat() : D1, M2, D2.empty() ? cv::Mat() : D2,
                      cv::Size(cal.rig.left.width, cal.rig.left.height), R, T, r1, r2, p1, p2, q,
                      cv::CALIB_ZERO_DISPARITY, 0);
    const YAML::Node yr = YAML::LoadFile(right);
    for (int i = 0; i < 12; ++i) {
      CHECK(std::abs(yr["projection_matrix"]["data"][i].as<double>() -
                     p2.at<double>(i / 4, i % 4)) < 1e-9);
    }
    for (int i = 0; i < 9; ++i) {
      CHECK(std::abs(y["rectification_matrix"]["data"][i].as<double>() -
                     r1.at<double>(i / 3, i % 3)) < 1e-12);
    }
    CHECK(p2.at<double>(0, 3) < 0);  // Tx = -fx' B for the right camera

    // Values round trip (PINHOLE/OPENCV4 come back as OPENCV5 with zero terms).
    const CameraModel back = ReadRosCameraInfo(left);
    CHECK(back.lens == (rational ? LensModel::kOpenCV8 : LensModel::kOpenCV5));
    RequireSameProjection(cal.rig.left, back);
    const Calibration pair = ReadRosStereoPair(left, right);
    RequireSameProjection(cal.rig.right, pair.rig.right);
    RequireSamePose(cal.rig.right_from_left, pair.rig.right_from_left, 1e-12);
  }
}

TEST_CASE("bad ROS camera_info gives errors naming the file and the field", "[unit][io]") {
  std::mt19937 rng(9);
  TempDir dir("io");
  Calibration cal;
  cal.rig.left = RandomCamera(LensModel::kOpenCV5, rng);
  cal.has_right = false;
  const std::string good = dir / "good.yaml";
  WriteRosCameraInfo(good, "", cal, false);
  const std::string text = ReadText(good);
  struct Case {
    std::string name, text, expect;
  };
  auto drop_line = [&](const std::string& key) {
    const size_t p = text.find(key);
    REQUIRE(p != std::string::npos);
    return text.substr(0, p) + text.substr(text.find('\n', p) + 1);
  };
  const std::vector<Case> cases = {
      {"no_width", drop_line("image_width"), "image_width"},
      {"no_model", drop_line("distortion_model"), "distortion_model"},
      {"fisheye", Replace(text, "plumb_bob", "equidistant"), "equidistant"},
      {"count",
       Replace(text, "distortion_model: plumb_bob", "distortion_model: rational_polynomial"), "8"},
      {"not_yaml", "image_width: [1, 2\n", "malformed"},
  };
  for (const Case& c : cases) {
    const std::string path = dir / (c.name + ".yaml");
    WriteFile(path, c.text);
    const std::string msg = InputErrorOf([&] { ReadRosCameraInfo(path); });
    INFO(c.name << ": " << msg);
    CHECK_THAT(msg, Catch::Contains(path));
    CHECK_THAT(msg, Catch::Contains(c.expect));
  }
}

// --- Kalibr ------------------------------------------------------------------------------------

namespace {
const char* kKalibr = R"(cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.9999972564778627, 0.0023120211135083, 0.0003434080420466, -0.1100738890637859]
  - [-0.0023171813589705, 0.9998980485068788, 0.0140898733320089, 0.0003991557704152]
  - [-0.0003107952197779, -0.0140906263925617, 0.9999006726463223, -0.0008536566225547]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  distortion_model: radtan
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
)";
}  // namespace

TEST_CASE("Kalibr camchain is read", "[unit][io]") {
  // EuRoC-like cam0/cam1 values in Kalibr's camchain layout.
  TempDir dir("io");
  const std::string path = dir / "camchain.yaml";
  WriteFile(path, kKalibr);
  CHECK(DetectCalFormat(path) == CalFormat::kKalibr);
  const Calibration cal = ReadKalibrCamchain(path);
  REQUIRE(cal.has_right);
  CHECK(cal.rig.left.lens == LensModel::kOpenCV4);
  CHECK(cal.rig.left.intrinsics == std::vector<double>{458.654, 457.296, 367.215, 248.375,
                                                       -0.28340811, 0.07395907, 0.00019359,
                                                       1.76187114e-05});
  CHECK(cal.rig.right.intrinsics[2] == 379.999);
  CHECK(cal.rig.left.width == 752);
  CHECK(cal.rig.left.height == 480);
  CHECK(cal.rig.right_from_left.translation.x() == -0.1100738890637859);
  // The file's rotation is orthonormal to ~1e-7 only; the reader takes the nearest rotation.
  Eigen::Matrix3d R_file;
  R_file << 0.9999972564778627, 0.0023120211135083, 0.0003434080420466, -0.0023171813589705,
      0.9998980485068788, 0.0140898733320089, -0.0003107952197779, -0.0140906263925617,
      0.9999006726463223;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R_file, Eigen::ComputeFullU | Eigen::ComputeFullV);
  CHECK((cal.rig.right_from_left.RotationMatrix() - svd.matrixU() * svd.matrixV().transpose())
            .norm() < 1e-12);
  CHECK((cal.rig.right_from_left.RotationMatrix() - R_file).norm() < 1e-6);
  CHECK(cal.rig.Baseline() == Approx(0.110078).margin(1e-6));

  const std::string equi = dir / "equidistant.yaml";
  WriteFile(equi, Replace(kKalibr, "distortion_model: radtan", "distortion_model: equidistant"));
  std::string msg = InputErrorOf([&] { ReadKalibrCamchain(equi); });
  CHECK_THAT(msg, Catch::Contains(equi));
  CHECK_THAT(msg, Catch::Contains("unsupported") && Catch::Contains("equidistant"));
  const std::string omni = dir / "omni.yaml";
  WriteFile(omni, Replace(kKalibr, "camera_model: pinhole", "camera_model: omni"));
  CHECK_THAT(InputErrorOf([&] { ReadKalibrCamchain(omni); }), Catch::Contains("omni"));
  const std::string no_t = dir / "no_t.yaml";
  WriteFile(no_t, Replace(kKalibr, "  T_cn_cnm1:", "  T_other:"));
  CHECK_THAT(InputErrorOf([&] { ReadKalibrCamchain(no_t); }), Catch::Contains("T_cn_cnm1"));
}

// --- CALDIR --------------------------------------------------------------------------------------

TEST_CASE("CALDIR round trip, contents and calibration.json", "[unit][io]") {
  std::mt19937 rng(10);
  TempDir tmp("io");
  for (LensModel lens : kModels) {
    Calibration cal =
        RandomCalibration(lens, lens == LensModel::kOpenCV8 ? LensModel::kOpenCV5 : lens, rng);
    cal.info = {{"method", "zhang-mrcal"},
                {"state_names", {"fx", "fy"}},
                {"values", {1.0, 2.0}},
                {"sigma", {0.1, 0.2}},
                {"covariance", {{0.01, 0.0}, {0.0, 0.04}}},
                {"timings_s", {{"solve", 1.5}}}};
    const std::string dir = tmp / ("cal-" + LensModelName(lens));
    WriteCalDir(dir, cal, false);
    for (const char* f : {"left.cameramodel", "right.cameramodel", "calibration.json", "opencv.yml",
                          "ros/left.yaml", "ros/right.yaml"}) {
      INFO(f);
      CHECK(std::filesystem::is_regular_file(dir + "/" + f));
    }
    // No temporary sibling is left behind.
    int entries = 0;
    for (const auto& e : std::filesystem::directory_iterator(tmp.path()))
      entries += e.path().filename().string().find(".tmp") != std::string::npos;
    CHECK(entries == 0);

    const Calibration back = ReadCalDir(dir);
    REQUIRE(back.has_right);
    RequireSameCamera(cal.rig.left, back.rig.left);
    RequireSameCamera(cal.rig.right, back.rig.right);
    RequireSamePose(cal.rig.right_from_left, back.rig.right_from_left);

    // The .cameramodel extrinsics: left identity, right = rt_right_left.
    const MrcalCameraModel l = ReadMrcalCameraModel(dir + "/left.cameramodel");
    CHECK(l.cam_from_ref.translation.norm() == 0);
    CHECK(RotationAngleBetween(l.cam_from_ref.rotation, Eigen::Quaterniond::Identity()) == 0);
    RequireSamePose(ReadMrcalCameraModel(dir + "/right.cameramodel").cam_from_ref,
                    cal.rig.right_from_left);

    const nlohmann::json& j = back.info;
    CHECK(j.at("format") == "stereocal-calibration/1");
    CHECK(j.at("software").at("version").get<std::string>().size() > 0);
    CHECK(j.at("method") == "zhang-mrcal");
    CHECK(j.at("covariance") == cal.info.at("covariance"));
    CHECK(j.at("timings_s").at("solve") == 1.5);
    CHECK(j.at("left").at("lensmodel") == LensModelName(lens));
    CHECK(j.at("left").at("intrinsics").get<std::vector<double>>() == cal.rig.left.intrinsics);
    CHECK(j.at("right").at("intrinsics").get<std::vector<double>>() == cal.rig.right.intrinsics);
    const std::vector<double> qv =
        j.at("right_from_left").at("quaternion_wxyz").get<std::vector<double>>();
    const Eigen::Quaterniond qj(qv[0], qv[1], qv[2], qv[3]);
    CHECK(RotationAngleBetween(qj, cal.rig.right_from_left.rotation) < 1e-12);
    const std::vector<double> rt = j.at("right_from_left").at("rt").get<std::vector<double>>();
    RequireSamePose(Rigid3::FromRt(rt.data()), cal.rig.right_from_left);
    CHECK(j.at("right_from_left").at("baseline_m").get<double>() ==
          Approx(cal.rig.Baseline()).epsilon(1e-15));

    // The other files in the folder carry the same rig.
    const Calibration cv = ReadOpenCvYaml(dir + "/opencv.yml");
    RequireSameCamera(cal.rig.right, cv.rig.right);
    RequireSamePose(cal.rig.right_from_left, cv.rig.right_from_left);
    const Calibration ros = ReadRosStereoPair(dir + "/ros/left.yaml", dir + "/ros/right.yaml");
    RequireSamePose(cal.rig.right_from_left, ros.rig.right_from_left);
    CHECK(DetectCalFormat(dir) == CalFormat::kCalDir);
  }
}

TEST_CASE("CALDIR refuses an existing folder without force and replaces with force", "[unit][io]") {
  std::mt19937 rng(11);
  TempDir tmp("io");
  const std::string dir = tmp / "cal";
  const Calibration stereo = RandomCalibration(LensModel::kOpenCV8, LensModel::kOpenCV8, rng);
  WriteCalDir(dir, stereo, false);
  const std::string msg = InputErrorOf([&] { WriteCalDir(dir, stereo, false); });
  CHECK_THAT(msg, Catch::Contains(dir));
  CHECK_THAT(msg, Catch::Contains("--force"));
  // An empty existing folder is fine.
  const std::string empty = tmp / "empty";
  std::filesystem::create_directories(empty);
  WriteCalDir(empty, stereo, false);
  CHECK(ReadCalDir(empty).has_right);

  // --force with a single camera: the old right camera files go, a user's notes stay.
  WriteFile(dir + "/notes.txt", "mine");
  Calibration mono;
  mono.rig.left = RandomCamera(LensModel::kOpenCV5, rng);
  mono.has_right = false;
  WriteCalDir(dir, mono, true);
  CHECK(ReadText(dir + "/notes.txt") == "mine");
  CHECK(!std::filesystem::exists(dir + "/right.cameramodel"));
  CHECK(!std::filesystem::exists(dir + "/ros/right.yaml"));
  const Calibration back = ReadCalDir(dir);
  CHECK(!back.has_right);
  RequireSameCamera(mono.rig.left, back.rig.left);
  CHECK(back.info.at("has_right") == false);
  CHECK(!back.info.contains("right_from_left"));
  cv::FileStorage fs(dir + "/opencv.yml", cv::FileStorage::READ);
  CHECK(!fs["M1"].empty());
  CHECK(fs["M2"].empty());

  // Writing over a file that is not a folder is refused even with force.
  const std::string file = tmp / "file";
  WriteFile(file, "x");
  CHECK_THAT(InputErrorOf([&] { WriteCalDir(file, mono, true); }),
             Catch::Contains("not a directory"));
}

TEST_CASE("CALDIR reader composes extrinsics with a non-identity reference", "[unit][io]") {
  std::mt19937 rng(12);
  TempDir tmp("io");
  const Calibration cal = RandomCalibration(LensModel::kOpenCV5, LensModel::kOpenCV5, rng);
  const Rigid3 left_from_ref = RandomRightFromLeft(rng);
  std::filesystem::create_directories(tmp / "cal");
  WriteMrcalCameraModel(tmp / "cal/left.cameramodel", cal.rig.left, left_from_ref, false);
  WriteMrcalCameraModel(tmp / "cal/right.cameramodel", cal.rig.right,
                        cal.rig.right_from_left * left_from_ref, false);
  const Calibration back = ReadCalDir(tmp / "cal");
  RequireSamePose(back.rig.right_from_left, cal.rig.right_from_left, 1e-12);
  CHECK(back.info.empty());

  CHECK_THAT(InputErrorOf([&] { ReadCalDir(tmp / "nope"); }), Catch::Contains("does not exist"));
  std::filesystem::create_directories(tmp / "empty");
  CHECK_THAT(InputErrorOf([&] { ReadCalDir(tmp / "empty"); }), Catch::Contains("left.cameramodel"));
  WriteFile(tmp / "cal/calibration.json", "{ not json");
  CHECK_THAT(InputErrorOf([&] { ReadCalDir(tmp / "cal"); }), Catch::Contains("calibration.json"));
}

TEST_CASE("calibration.json: the typed view round-trips and names a shared key of the wrong type",
          "[unit][io]") {
  const nlohmann::json j = {{"format", "stereocal-calibration/1"},
                            {"method", "sre"},
                            {"lens_model", "LENSMODEL_OPENCV5"},
                            {"inputs", {{"session", "s"}, {"init", "i"}, {"prior", "i"}}},
                            {"state",
                             {{"names", {"left.fx", "yaw"}},
                              {"values", {1238.5, -0.03}},
                              {"sigma", {0.5, nullptr}},
                              {"free", {"left.fx"}},
                              {"covariance", {{0.25}}},
                              {"covariance_names", {"left.fx"}},
                              {"variance_factor", 1.5},
                              {"extra_state_key", 7}}},
                            {"accepted", false},
                            {"acceptance", {{"reasons", {"too few"}}}},
                            {"timings_s", {{"solve", 1.5}, {"total", 2}}},
                            {"triplets", {{"sre1", {{"used", 10}}}}}};
  const CalibrationInfo info = ParseCalibrationInfo(j);
  CHECK(info.method == "sre");
  REQUIRE(info.state);
  CHECK(info.state->names == std::vector<std::string>{"left.fx", "yaw"});
  CHECK(info.state->SigmaOf("left.fx") == 0.5);
  CHECK_FALSE(info.state->SigmaOf("yaw"));  // null: unknown
  CHECK_FALSE(info.state->SigmaOf("pitch"));
  CHECK(*info.accepted == false);
  CHECK(info.timings_s.at("total") == 2);
  CHECK(info.extra.at("triplets").at("sre1").at("used") == 10);
  nlohmann::json back = ToJson(info);
  CHECK(back.at("state").at("sigma")[1].is_number());  // NaN: nlohmann writes it as null
  CHECK(nlohmann::json::parse(back.dump()) == j);
  CHECK(ParseCalibrationInfo(nlohmann::json()).extra.empty());

  auto error_of = [](nlohmann::json bad) {
    try {
      ParseCalibrationInfo(bad);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  nlohmann::json bad = j;
  bad["state"]["sigma"] = {0.5};
  CHECK_THAT(error_of(bad), Catch::Contains("'state.sigma' has 1 entries, 'state.names' 2"));
  bad = j;
  bad["state"]["names"][1] = 3;
  CHECK_THAT(error_of(bad), Catch::Contains("'state.names[1]' must be a string"));
  bad = j;
  bad["accepted"] = "yes";
  CHECK_THAT(error_of(bad), Catch::Contains("'accepted'"));
  bad = j;
  bad["timings_s"]["total"] = "2 s";
  CHECK_THAT(error_of(bad), Catch::Contains("'timings_s.total' must be a number"));
  CHECK_THAT(error_of(nlohmann::json::array()), Catch::Contains("JSON object"));
}

TEST_CASE("calibration.json as WriteCalDir writes it: schema, and ReadCalDir's key check",
          "[unit][io]") {
  std::mt19937 rng(14);
  TempDir tmp("io");
  Calibration stereo = RandomCalibration(LensModel::kOpenCV5, LensModel::kOpenCV5, rng);
  stereo.info = {{"method", "test"}, {"timings_s", {{"total", 0.5}}}};
  WriteCalDir(tmp / "stereo", stereo, false);
  Calibration mono;
  mono.rig.left = RandomCamera(LensModel::kOpenCV8, rng);
  mono.has_right = false;
  WriteCalDir(tmp / "mono", mono, false);
  for (const char* dir : {"stereo", "mono"}) {
    const auto v =
        test::ValidateJson("calibration", tmp / (std::string(dir) + "/calibration.json"));
    INFO(dir << ": " << v.output);
    CHECK(v.exit_code == 0);
  }
  // A writer's info with a shared key of the wrong type is a bug, refused before any file.
  Calibration wrong = stereo;
  wrong.info["state"] = {{"names", "left.fx"}};
  CHECK_THROWS_AS(WriteCalDir(tmp / "wrong", wrong, false), std::invalid_argument);
  CHECK_FALSE(std::filesystem::exists(tmp / "wrong"));
  // A file with one: the reader names the file and the key.
  WriteFile(tmp / "stereo/calibration.json", R"({"format": "stereocal-calibration/1",
                                                 "state": {"names": ["a"], "values": [1],
                                                           "sigma": "0.1"}})");
  const std::string msg = InputErrorOf([&] { ReadCalDir(tmp / "stereo"); });
  CHECK_THAT(msg, Catch::Contains("calibration.json"));
  CHECK_THAT(msg, Catch::Contains("'state.sigma'"));
}

TEST_CASE("format detection and ReadAnyCalibration", "[unit][io]") {
  std::mt19937 rng(13);
  TempDir tmp("io");
  const Calibration cal = RandomCalibration(LensModel::kOpenCV8, LensModel::kOpenCV8, rng);
  WriteCalDir(tmp / "cal", cal, false);
  CHECK(DetectCalFormat(tmp / "cal") == CalFormat::kCalDir);
  CHECK(DetectCalFormat(tmp / "cal/left.cameramodel") == CalFormat::kMrcal);
  CHECK(DetectCalFormat(tmp / "cal/opencv.yml") == CalFormat::kOpenCv);
  CHECK(DetectCalFormat(tmp / "cal/ros/left.yaml") == CalFormat::kRos);
  CHECK(DetectCalFormat(tmp / "cal/ros") == CalFormat::kRos);
  for (const std::string p : {"cal", "cal/opencv.yml", "cal/ros"}) {
    const Calibration back = ReadAnyCalibration(tmp / p);
    INFO(p);
    REQUIRE(back.has_right);
    RequireSameProjection(cal.rig.right, back.rig.right);
    RequireSamePose(cal.rig.right_from_left, back.rig.right_from_left);
  }
  const Calibration mono = ReadAnyCalibration(tmp / "cal/right.cameramodel");
  CHECK(!mono.has_right);
  RequireSameCamera(cal.rig.right, mono.rig.left);
  WriteFile(tmp / "x.txt", "hello: world\n");
  const std::string msg = InputErrorOf([&] { DetectCalFormat(tmp / "x.txt"); });
  CHECK_THAT(msg, Catch::Contains("x.txt"));
  CHECK_THAT(msg, Catch::Contains("unknown calibration format"));
}
