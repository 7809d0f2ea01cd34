// ROS camera_info YAML (camera_calibration_parsers' layout) and Kalibr camchain YAML, through
// yaml-cpp (cv::FileStorage cannot read either: no %YAML:1.0 header).
//
// ROS: distortion_model plumb_bob = k1 k2 p1 p2 k3 (always 5), rational_polynomial = k1 k2 p1 p2
// k3 k4 k5 k6 (8). PINHOLE and OPENCV4 are written as plumb_bob with the missing terms zero and
// read back as OPENCV5 (the same projection). R, P: the rectification of a stereo pair
// (cv::stereoRectify, as ROS' stereo calibrator writes them); a single camera gets R = I, P =
// [K|0].
//
// Kalibr: cam0 / cam1 with camera_model pinhole, intrinsics [fu fv pu pv], distortion_model
// radtan (k1 k2 r1 r2 = OpenCV's k1 k2 p1 p2) or none, resolution [w h], and on cam1 T_cn_cnm1,
// the 4x4 transform from cam0 to cam1 coordinates (right_from_left).
#include <yaml-cpp/yaml.h>

#include <Eigen/LU>
#include <sstream>

#include "core/calibration_io.h"
#include "core/calibration_io_internal.h"
#include "core/error.h"

namespace stereocal {

using io_internal::FormatDouble;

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
  std::vector<double> d = camera.Distortion();
  const bool rational = camera.lens == LensModel::kOpenCV8;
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
    io_internal::CheckOverwrite(right_path, force);
  }
  io_internal::CheckOverwrite(left_path, force);
  std::string left, right;
  io_internal::RosCameraInfoTexts(cal, &left, &right);
  io_internal::WriteTextFileAtomic(left_path, left, force);
  if (cal.has_right) io_internal::WriteTextFileAtomic(right_path, right, force);
}

namespace {

YAML::Node LoadYaml(const std::string& path) {
  const std::string text = io_internal::ReadTextFile(path);
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw FileError(path, "malformed: the top level must be a YAML map");
    return root;
  } catch (const YAML::Exception& e) {
    throw FileError(path,
                    "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

// "where" names the field for messages, e.g. "camera_matrix.data".
double Number(const YAML::Node& n, const std::string& path, const std::string& where) {
  if (!n.IsScalar()) throw FileError(path, "'" + where + "' must be a number");
  double v;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw FileError(path, "'" + where + "' must be a number, found '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) throw FileError(path, "'" + where + "' is not finite");
  return v;
}

int PositiveInt(const YAML::Node& n, const std::string& path, const std::string& where) {
  int v = 0;
  try {
    v = n.as<int>();
  } catch (const YAML::Exception&) {
    throw FileError(path, "'" + where + "' must be a positive integer");
  }
  if (v <= 0)
    throw FileError(path, "'" + where + "' must be a positive integer, is " + std::to_string(v));
  return v;
}

YAML::Node Require(const YAML::Node& parent, const std::string& key, const std::string& path,
                   const std::string& prefix = "") {
  if (!parent.IsMap() || !parent[key]) throw FileError(path, "missing '" + prefix + key + "'");
  return parent[key];
}

std::vector<double> NumberSeq(const YAML::Node& n, const std::string& path,
                              const std::string& where) {
  if (!n.IsSequence()) throw FileError(path, "'" + where + "' must be a list of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < n.size(); ++i)
    out.push_back(Number(n[i], path, where + "[" + std::to_string(i) + "]"));
  return out;
}

// A {rows, cols, data} matrix of the given shape.
Eigen::MatrixXd RosMatrix(const YAML::Node& root, const std::string& key, int rows, int cols,
                          const std::string& path) {
  const YAML::Node m = Require(root, key, path);
  const std::vector<double> data =
      NumberSeq(Require(m, "data", path, key + "."), path, key + ".data");
  if (static_cast<int>(data.size()) != rows * cols) {
    throw FileError(path, "'" + key + ".data' must have " + std::to_string(rows * cols) +
                              " numbers, has " + std::to_string(data.size()));
  }
  Eigen::MatrixXd out(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) out(r, c) = data[r * cols + c];
  return out;
}

Eigen::Matrix3d CheckedRotation(const Eigen::Matrix3d& R, const std::string& path,
                                const std::string& what) {
  return io_internal::NearestRotation(R, path, what);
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
  if (!lens) throw FileError(path, "unsupported number of distortion coefficients");
  CameraModel c;
  c.lens = *lens;
  c.intrinsics = {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  c.intrinsics.insert(c.intrinsics.end(), distortion.begin(), distortion.end());
  c.width = width;
  c.height = height;
  io_internal::CheckCamera(c, path, "the");
  return c;
}

struct RosInfo {
  CameraModel camera;
  Eigen::Matrix3d R;
  Eigen::Matrix<double, 3, 4> P;
};

RosInfo ReadRosInfo(const std::string& path) {
  const YAML::Node root = LoadYaml(path);
  RosInfo info;
  const int width = PositiveInt(Require(root, "image_width", path), path, "image_width");
  const int height = PositiveInt(Require(root, "image_height", path), path, "image_height");
  const Eigen::MatrixXd K = RosMatrix(root, "camera_matrix", 3, 3, path);
  const YAML::Node model_node = Require(root, "distortion_model", path);
  const std::string model = model_node.IsScalar() ? model_node.Scalar() : "";
  const YAML::Node dist = Require(root, "distortion_coefficients", path);
  const std::vector<double> d = NumberSeq(Require(dist, "data", path, "distortion_coefficients."),
                                          path, "distortion_coefficients.data");
  size_t expected = 0;
  if (model == "plumb_bob") {
    expected = 5;
  } else if (model == "rational_polynomial") {
    expected = 8;
  } else {
    throw FileError(path, "unsupported distortion_model '" + model +
                              "' (stereocal reads plumb_bob and rational_polynomial)");
  }
  if (d.size() != expected) {
    throw FileError(path, "distortion_model " + model + " needs " + std::to_string(expected) +
                              " distortion_coefficients, found " + std::to_string(d.size()));
  }
  info.camera = CameraFromK(K, d, width, height, path, "camera_matrix");
  info.R = root["rectification_matrix"]
               ? Eigen::Matrix3d(RosMatrix(root, "rectification_matrix", 3, 3, path))
               : Eigen::Matrix3d::Identity();
  if (root["projection_matrix"]) {
    info.P = RosMatrix(root, "projection_matrix", 3, 4, path);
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
  const Eigen::Matrix3d R1 = CheckedRotation(left.R, left_path, "rectification_matrix");
  const Eigen::Matrix3d R2 = CheckedRotation(right.R, right_path, "rectification_matrix");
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

// --- Kalibr ------------------------------------------------------------------------------------

namespace {

CameraModel ReadKalibrCamera(const YAML::Node& cam, const std::string& name,
                             const std::string& path) {
  const std::string p = name + ".";
  const YAML::Node model_node = Require(cam, "camera_model", path, p);
  const std::string model = model_node.IsScalar() ? model_node.Scalar() : "";
  if (model != "pinhole") {
    throw FileError(path,
                    name + ": unsupported camera_model '" + model + "' (stereocal reads pinhole)");
  }
  const std::vector<double> k =
      NumberSeq(Require(cam, "intrinsics", path, p), path, p + "intrinsics");
  if (k.size() != 4) throw FileError(path, "'" + p + "intrinsics' must be [fu, fv, pu, pv]");
  const YAML::Node dmodel_node = Require(cam, "distortion_model", path, p);
  const std::string dmodel = dmodel_node.IsScalar() ? dmodel_node.Scalar() : "";
  std::vector<double> d;
  if (dmodel == "radtan") {
    d = NumberSeq(Require(cam, "distortion_coeffs", path, p), path, p + "distortion_coeffs");
    if (d.size() != 4)
      throw FileError(path,
                      "'" + p + "distortion_coeffs' (radtan) must have 4 values [k1, k2, r1, r2]");
  } else if (dmodel != "none") {
    throw FileError(
        path, name + ": unsupported distortion_model '" + dmodel +
                  "' (stereocal reads radtan and none; equidistant/fov are other lens families)");
  }
  const std::vector<double> res =
      NumberSeq(Require(cam, "resolution", path, p), path, p + "resolution");
  if (res.size() != 2 || res[0] < 1 || res[1] < 1 || res[0] != std::floor(res[0]) ||
      res[1] != std::floor(res[1])) {
    throw FileError(path, "'" + p + "resolution' must be [width, height] positive integers");
  }
  Eigen::MatrixXd K = Eigen::Matrix3d::Identity();
  K(0, 0) = k[0];
  K(1, 1) = k[1];
  K(0, 2) = k[2];
  K(1, 2) = k[3];
  return CameraFromK(K, d, static_cast<int>(res[0]), static_cast<int>(res[1]), path,
                     p + "intrinsics");
}

}  // namespace

Calibration ReadKalibrCamchain(const std::string& path) {
  const YAML::Node root = LoadYaml(path);
  Calibration cal;
  cal.rig.left = ReadKalibrCamera(Require(root, "cam0", path), "cam0", path);
  cal.has_right = static_cast<bool>(root["cam1"]);
  if (!cal.has_right) return cal;
  const YAML::Node cam1 = root["cam1"];
  cal.rig.right = ReadKalibrCamera(cam1, "cam1", path);
  const YAML::Node T = Require(cam1, "T_cn_cnm1", path, "cam1.");
  if (!T.IsSequence() || T.size() != 4)
    throw FileError(path, "'cam1.T_cn_cnm1' must be a 4x4 matrix");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const std::vector<double> row =
        NumberSeq(T[r], path, "cam1.T_cn_cnm1[" + std::to_string(r) + "]");
    if (row.size() != 4) throw FileError(path, "'cam1.T_cn_cnm1' must be a 4x4 matrix");
    for (int c = 0; c < 4; ++c) m(r, c) = row[c];
  }
  if (m.row(3).cwiseAbs().maxCoeff() != 1.0 || m(3, 3) != 1.0 || m(3, 0) != 0 || m(3, 1) != 0 ||
      m(3, 2) != 0) {
    throw FileError(path, "'cam1.T_cn_cnm1' last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d R = CheckedRotation(m.topLeftCorner<3, 3>(), path, "cam1.T_cn_cnm1");
  cal.rig.right_from_left = Rigid3(R, Eigen::Vector3d(m.topRightCorner<3, 1>()));
  return cal;
}

}  // namespace stereocal
