// ROS camera_info YAML (camera_calibration_parsers' layout), through core's strict YAML reader
// (cv::FileStorage cannot read it: no %YAML:1.0 header): unknown keys are errors, and messages
// name the file, the line and the key. The YAML helpers here are shared with the Kalibr reader
// (calibration_io_kalibr.cc).
//
// ROS: distortion_model plumb_bob = k1 k2 p1 p2 k3 (always 5), rational_polynomial = k1 k2 p1 p2
// k3 k4 k5 k6 (8). PINHOLE and OPENCV4 are written as plumb_bob with the missing terms zero and
// read back as OPENCV5 (the same projection). R, P: the rectification of a stereo pair
// (cv::stereoRectify, as ROS' stereo calibrator writes them); a single camera gets R = I, P =
// [K|0].

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/calibration_io.h"
#include "core/calibration_io_internal.h"
#include "core/error.h"
#include "core/lens_models.h"
#include "core/rectify.h"
#include "core/yaml_reader.h"

namespace stereocal {

using io_internal::CameraFromK;
using io_internal::FormatDouble;
using io_internal::LoadYaml;
using io_internal::NumberSeq;
using io_internal::Require;

namespace io_internal {

namespace {
template <typename Matrix>
void PutMatrix(std::ostringstream& s, const char* key, const Matrix& m) {
  s << key << ":\n  rows: " << m.rows() << "\n  cols: " << m.cols() << "\n  data: [";
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) s << (r || c ? ", " : "") << FormatDouble(m(r, c));
  s << "]\n";
}
}  // namespace

std::string RosCameraInfoText(const CameraModel& camera, const std::string& camera_name,
                              const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P) {
  const int n_opencv = OpenCVDistortionCount(camera.lens);
  if (n_opencv < 0)
    throw InputError("ROS camera_info: no distortion_model holds the lens model " +
                     LensModelName(camera.lens));
  std::vector<double> d = camera.Distortion();
  const bool rational = n_opencv > 5;  // plumb_bob holds at most 5 coefficients
  d.resize(rational ? 8 : 5, 0.0);
  std::ostringstream s;
  s << "image_width: " << camera.width << "\n";
  s << "image_height: " << camera.height << "\n";
  s << "camera_name: " << camera_name << "\n";
  PutMatrix(s, "camera_matrix", camera.K());
  s << "distortion_model: " << (rational ? "rational_polynomial" : "plumb_bob") << "\n";
  PutMatrix(s, "distortion_coefficients",
            Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>>(d.data(), 1, d.size()));
  PutMatrix(s, "rectification_matrix", R);
  PutMatrix(s, "projection_matrix", P);
  return s.str();
}

void RosCameraInfoTexts(const Calibration& cal, std::string* left, std::string* right) {
  if (!cal.has_right) {
    Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
    P.leftCols<3>() = cal.rig.left.K();
    *left = RosCameraInfoText(cal.rig.left, "left", Eigen::Matrix3d::Identity(), P);
    right->clear();
    return;
  }
  const Rectification rect = StereoRectify(cal.rig);
  *left = RosCameraInfoText(cal.rig.left, "left", rect.R1, rect.P1);
  *right = RosCameraInfoText(cal.rig.right, "right", rect.R2, rect.P2);
}

}  // namespace io_internal

void WriteRosCameraInfo(const std::string& left_path, const std::string& right_path,
                        const Calibration& cal, bool force) {
  io_internal::CheckCamera(cal.rig.left, left_path, "left");
  if (cal.has_right) {
    io_internal::CheckCamera(cal.rig.right, right_path, "right");
    if (right_path.empty())
      throw InputError(left_path +
                       ": a stereo calibration needs a path for the right camera_info too");
    CheckOverwrite(right_path, force);
  }
  CheckOverwrite(left_path, force);
  std::string left, right;
  io_internal::RosCameraInfoTexts(cal, &left, &right);
  WriteTextFileAtomic(left_path, left, force);
  if (cal.has_right) WriteTextFileAtomic(right_path, right, force);
}

namespace io_internal {

// The file through core's YamlNode (messages "FILE[:LINE]: KEY: problem"); "malformed" names a
// syntax error, as for every calibration format.
YamlNode LoadYaml(const std::string& path) {
  const std::string text = ReadTextFile(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw FileError(path,
                    "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  YamlNode node(root, path);
  if (!root.IsMap()) node.Fail("malformed: the top level must be a YAML map");
  return node;
}

// A required child; a missing one is named with the parent's line.
YamlNode Require(const YamlNode& parent, const char* key) {
  if (!parent.Has(key)) YamlNode(parent.raw(), parent.file(), parent.Sub(key)).Fail("missing");
  return parent[key];
}

std::vector<double> NumberSeq(const YamlNode& n) {
  std::vector<double> out;
  for (size_t i = 0; i < n.SeqSize(); ++i) out.push_back(n.At(i).Double());
  return out;
}

CameraModel CameraFromK(const Eigen::MatrixXd& K, const std::vector<double>& distortion, int width,
                        int height, const std::string& path, const std::string& key) {
  if (std::abs(K(0, 1)) > 1e-12 * std::abs(K(0, 0))) {
    throw FileError(path, "'" + key + "' has a skew term; the mrcal/OpenCV lens models have none");
  }
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    throw FileError(path, "'" + key + "' is not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  const std::optional<LensModel> lens =
      LensModelForDistortionCount(static_cast<int>(distortion.size()));
  if (!lens)
    throw FileError(path, "the distortion has " + std::to_string(distortion.size()) +
                              " coefficients; stereocal supports " + SupportedDistortionCounts());
  CameraModel c;
  c.lens = *lens;
  c.intrinsics = {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  c.intrinsics.insert(c.intrinsics.end(), distortion.begin(), distortion.end());
  c.width = width;
  c.height = height;
  CheckCamera(c, path, "the");
  return c;
}

}  // namespace io_internal

namespace {

// camera_calibration_parsers' keys (what cameracalibrator.py writes).
const std::initializer_list<const char*> kRosKeys = {
    "image_width",          "image_height",     "camera_name",
    "camera_matrix",        "distortion_model", "distortion_coefficients",
    "rectification_matrix", "projection_matrix"};

int PositiveInt(const YamlNode& n) {
  const long long v = n.Int();
  if (v <= 0 || v > std::numeric_limits<int>::max())
    n.Fail("must be a positive integer, is " + std::to_string(v));
  return static_cast<int>(v);
}

// A {rows, cols, data} matrix of the given shape; rows and cols, when given, must say the same.
Eigen::MatrixXd RosMatrix(const YamlNode& root, const char* key, int rows, int cols) {
  const YamlNode m = Require(root, key);
  m.ExpectMap({"rows", "cols", "data"});
  const std::vector<double> data = NumberSeq(Require(m, "data"));
  if (static_cast<int>(data.size()) != rows * cols) {
    m["data"].Fail("must have " + std::to_string(rows * cols) + " numbers, has " +
                   std::to_string(data.size()));
  }
  if (m.Has("rows") && m["rows"].Int() != rows) m["rows"].Fail("must be " + std::to_string(rows));
  if (m.Has("cols") && m["cols"].Int() != cols) m["cols"].Fail("must be " + std::to_string(cols));
  Eigen::MatrixXd out(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) out(r, c) = data[r * cols + c];
  return out;
}

struct RosInfo {
  CameraModel camera;
  Eigen::Matrix3d R;
  Eigen::Matrix<double, 3, 4> P;
};

// distortion_model and its coefficients: plumb_bob 5, rational_polynomial 8.
std::vector<double> RosDistortion(const YamlNode& root) {
  const YamlNode model_node = Require(root, "distortion_model");
  const std::string model = model_node.String();
  size_t expected = 0;
  if (model == "plumb_bob") {
    expected = 5;
  } else if (model == "rational_polynomial") {
    expected = 8;
  } else {
    model_node.Fail("unsupported distortion_model '" + model +
                    "' (stereocal reads plumb_bob and rational_polynomial)");
  }
  const YamlNode dist = Require(root, "distortion_coefficients");
  dist.ExpectMap({"rows", "cols", "data"});
  std::vector<double> d = NumberSeq(Require(dist, "data"));
  if (d.size() != expected) {
    dist["data"].Fail("distortion_model " + model + " needs " + std::to_string(expected) +
                      " distortion_coefficients, found " + std::to_string(d.size()));
  }
  return d;
}

RosInfo ReadRosInfo(const std::string& path) {
  const YamlNode root = LoadYaml(path);
  root.ExpectMap(kRosKeys);
  RosInfo info;
  const int width = PositiveInt(Require(root, "image_width"));
  const int height = PositiveInt(Require(root, "image_height"));
  const Eigen::MatrixXd K = RosMatrix(root, "camera_matrix", 3, 3);
  const std::vector<double> d = RosDistortion(root);
  info.camera = CameraFromK(K, d, width, height, path, "camera_matrix");
  info.R = root.Has("rectification_matrix")
               ? Eigen::Matrix3d(RosMatrix(root, "rectification_matrix", 3, 3))
               : Eigen::Matrix3d::Identity();
  if (root.Has("projection_matrix")) {
    info.P = RosMatrix(root, "projection_matrix", 3, 4);
  } else {
    info.P.setZero();
    info.P.leftCols<3>() = K;
  }
  return info;
}

}  // namespace

CameraModel ReadRosCameraInfo(const std::string& path) { return ReadRosInfo(path).camera; }

Calibration ReadRosStereoPair(const std::string& left_path, const std::string& right_path) {
  const RosInfo left = ReadRosInfo(left_path);
  const RosInfo right = ReadRosInfo(right_path);
  if (!left.camera.SameSize(right.camera)) {
    throw FileError(right_path, "image size differs from " + left_path);
  }
  // x_rect_left = R1 x_left; x_rect_right = R2 x_right; the rectified right frame is the
  // rectified left one translated by t = K'^-1 P2[:,3] (P2 = K' [I | t]). So
  // x_right = R2^T (R1 x_left + t).
  const Eigen::Matrix3d R1 =
      io_internal::NearestRotation(left.R, left_path, "rectification_matrix");
  const Eigen::Matrix3d R2 =
      io_internal::NearestRotation(right.R, right_path, "rectification_matrix");
  const Eigen::Matrix3d K2 = right.P.leftCols<3>();
  if (std::abs(K2.determinant()) < 1e-12) {
    throw FileError(right_path, "'projection_matrix' has a singular left 3x3 block");
  }
  const Eigen::Vector3d t = K2.inverse() * right.P.col(3);
  Calibration cal;
  cal.rig.left = left.camera;
  cal.rig.right = right.camera;
  cal.has_right = true;
  cal.rig.right_from_left =
      Rigid3(Eigen::Matrix3d(R2.transpose() * R1), Eigen::Vector3d(R2.transpose() * t));
  if (cal.rig.right_from_left.translation.norm() == 0) {
    throw FileError(right_path,
                    "'projection_matrix' has no baseline (P[0,3] = 0): not the right "
                    "camera of a rectified stereo pair");
  }
  return cal;
}

}  // namespace stereocal
