// OpenCV stereo YAML (the layout of OpenCV's samples/cpp/stereo_calib.cpp, one file) through
// cv::FileStorage; the rectification comes from core/rectify.h (cv::stereoRectify).
//
//   M1 D1 [M2 D2 R T E F R1 R2 P1 P2 Q] image_size
//   R, T: right_from_left (x_right = R x_left + T), T in metres; M: K; D: k1 k2 p1 p2 [k3 [k4 k5
//   k6]] E = [T]x R;  F = M2^-T E M1^-1 scaled to F(2,2) = 1 as cv::stereoCalibrate does R1 R2 P1
//   P2 Q: cv::stereoRectify(..., CALIB_ZERO_DISPARITY, alpha = 0)
// Also written: lensmodel1/lensmodel2 (mrcal names), because an OpenCV D cannot tell PINHOLE
// from OPENCV4 with zeros, and T_unit ("m"), because a baseline alone cannot always tell metres
// from millimetres; OpenCV's readers ignore unknown keys.
//
// Read: the image size as image_size/imageSize ([w, h], or a 1x2 / 2x1 opencv-matrix as Python's
// cv2.FileStorage writes a numpy array), or image_width + image_height (OpenCV's calibration
// sample), or --image-size; the cameras as M1 D1 [M2 D2 R T] or camera_matrix +
// distortion_coefficients (the calibration sample, one camera).

// Eigen (through our headers) must come before opencv2/core/eigen.hpp.
#include <Eigen/LU>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <optional>

#include "core/atomic_file.h"
#include "core/calibration_io.h"
#include "core/calibration_io_internal.h"
#include "core/error.h"
#include "core/lens_models.h"
#include "core/opencv_camera.h"
#include "core/rectify.h"

namespace stereocal {

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& t) {
  Eigen::Matrix3d s;
  s << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return s;
}

}  // namespace

namespace io_internal {

std::string OpenCvYamlText(const Calibration& cal) {
  const StereoRig& rig = cal.rig;
  if (cal.has_right && !rig.left.SameSize(rig.right)) {
    throw InputError("opencv.yml has one image_size, but the left camera is " +
                     std::to_string(rig.left.width) + "x" + std::to_string(rig.left.height) +
                     " and the right " + std::to_string(rig.right.width) + "x" +
                     std::to_string(rig.right.height));
  }
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_size" << cv::Size(rig.left.width, rig.left.height);
  fs << "lensmodel1" << LensModelName(rig.left.lens);
  fs << "M1" << OpenCvCameraMatrix(rig.left) << "D1" << OpenCvDistortionRow(rig.left, "opencv.yml");
  if (cal.has_right) {
    fs << "lensmodel2" << LensModelName(rig.right.lens);
    fs << "M2" << OpenCvCameraMatrix(rig.right) << "D2"
       << OpenCvDistortionRow(rig.right, "opencv.yml");
    const Eigen::Matrix3d R = rig.right_from_left.RotationMatrix();
    const Eigen::Vector3d t = rig.right_from_left.translation;
    const Eigen::Matrix3d E = Skew(t) * R;
    Eigen::Matrix3d F = rig.right.K().inverse().transpose() * E * rig.left.K().inverse();
    if (std::abs(F(2, 2)) > 0) F /= F(2, 2);  // cv::stereoCalibrate's normalisation
    const Rectification rect = StereoRectify(rig);
    cv::Mat m;
    auto put = [&](const char* name, const auto& eigen_matrix) {
      cv::eigen2cv(Eigen::MatrixXd(eigen_matrix), m);
      fs << name << m;
    };
    put("R", R);
    put("T", t);
    fs << "T_unit"
       << "m";
    put("E", E);
    put("F", F);
    put("R1", rect.R1);
    put("R2", rect.R2);
    put("P1", rect.P1);
    put("P2", rect.P2);
    put("Q", rect.Q);
  }
  return fs.releaseAndGetString();
}

}  // namespace io_internal

void WriteOpenCvYaml(const std::string& path, const Calibration& cal, bool force) {
  io_internal::CheckCamera(cal.rig.left, path, "left");
  if (cal.has_right) io_internal::CheckCamera(cal.rig.right, path, "right");
  std::string text;
  try {
    text = io_internal::OpenCvYamlText(cal);
  } catch (const InputError& e) {
    throw FileError(path, e.what());
  }
  WriteTextFileAtomic(path, text, force);
}

namespace {

// |T| above this is millimetres (no stereo rig has a 5 m baseline) and below kMaxMetresBaseline
// metres (none has a 2 mm one); in between the unit must be stated (--t-unit).
constexpr double kMinMillimetresBaseline = 5.0;
constexpr double kMaxMetresBaseline = 2.0;
constexpr double kMillimetresPerMetre = 1000.0;

cv::Mat ReadMatrix(const cv::FileStorage& fs, const std::string& path, const char* key,
                   bool required) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) {
    if (required) throw FileError(path, std::string("missing '") + key + "'");
    return {};
  }
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throw FileError(path, std::string("'") + key + "' is not an opencv-matrix: " + e.what());
  }
  if (m.empty() && required) {
    throw FileError(path, std::string("'") + key + "' is not an opencv-matrix (or is empty)");
  }
  if (m.empty()) return m;
  if (m.channels() != 1) throw FileError(path, std::string("'") + key + "' must have one channel");
  cv::Mat d;
  m.convertTo(d, CV_64F);
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c)
      if (!std::isfinite(d.at<double>(r, c))) {
        throw FileError(path, std::string("'") + key + "' has a non-finite element at (" +
                                  std::to_string(r) + ", " + std::to_string(c) + ")");
      }
  return d;
}

// The keys of one camera: M1 D1 / M2 D2 (stereo_calib) or camera_matrix distortion_coefficients
// (the calibration sample).
struct CameraKeys {
  std::string k, d, lensmodel, which;
};

CameraModel ReadCamera(const cv::FileStorage& fs, const std::string& path, const CameraKeys& keys,
                       const cv::Size& size) {
  const std::string& M = keys.k;
  const std::string& D = keys.d;
  const cv::Mat k = ReadMatrix(fs, path, M.c_str(), true);
  if (k.rows != 3 || k.cols != 3) {
    throw FileError(path, "'" + M + "' must be 3x3, is " + std::to_string(k.rows) + "x" +
                              std::to_string(k.cols));
  }
  const double fx = k.at<double>(0, 0), fy = k.at<double>(1, 1);
  if (std::abs(k.at<double>(0, 1)) > 1e-12 * std::abs(fx)) {
    throw FileError(path, "'" + M + "' has a skew term; the mrcal/OpenCV lens models have none");
  }
  if (k.at<double>(1, 0) != 0 || k.at<double>(2, 0) != 0 || k.at<double>(2, 1) != 0 ||
      k.at<double>(2, 2) != 1) {
    throw FileError(path, "'" + M + "' is not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  const cv::Mat d = ReadMatrix(fs, path, D.c_str(), true);
  if (!d.empty() && d.rows != 1 && d.cols != 1) {
    throw FileError(path, "'" + D + "' must be a vector");
  }
  const int n = static_cast<int>(d.total());
  std::optional<LensModel> lens = LensModelForDistortionCount(n);
  if (!lens) {
    std::string why = "'" + D + "' has " + std::to_string(n) +
                      " coefficients; stereocal supports " + SupportedDistortionCounts();
    if (n == 12 || n == 14) why += " (OpenCV's thin-prism/tilted models are not supported)";
    throw FileError(path, why);
  }
  std::vector<double> p = {fx, fy, k.at<double>(0, 2), k.at<double>(1, 2)};
  for (int i = 0; i < n; ++i) p.push_back(d.at<double>(i));
  // lensmodelN (written by us) tells PINHOLE from an all-zero OPENCV4.
  const cv::FileNode model_node = fs[keys.lensmodel];
  if (model_node.isString()) {
    const std::optional<LensModel> named = LensModelFromName(static_cast<std::string>(model_node));
    if (named == LensModel::kPinhole && n == 4 && p[4] == 0 && p[5] == 0 && p[6] == 0 &&
        p[7] == 0) {
      lens = LensModel::kPinhole;
      p.resize(4);
    }
  }
  CameraModel camera;
  camera.lens = *lens;
  camera.intrinsics = p;
  camera.width = size.width;
  camera.height = size.height;
  io_internal::CheckCamera(camera, path, keys.which);
  return camera;
}

// image_size / imageSize as [w, h] (cv::Size) or a 1x2 / 2x1 opencv-matrix (a numpy array written
// by cv2), else image_width + image_height; nothing when the file has no size.
std::optional<cv::Size> FileImageSize(const cv::FileStorage& fs, const std::string& path) {
  const char* const kBad =
      "'image_size' must be [width, height] or a 1x2 / 2x1 opencv-matrix of two positive "
      "integers";
  cv::FileNode node = fs["image_size"];
  if (node.empty()) node = fs["imageSize"];
  if (!node.empty() && !node.isNone()) {
    std::vector<double> wh;
    if (node.isSeq() && node.size() == 2 && node[0].isInt() && node[1].isInt()) {
      wh = {static_cast<double>(static_cast<int>(node[0])),
            static_cast<double>(static_cast<int>(node[1]))};
    } else if (node.isMap()) {
      const cv::Mat m = ReadMatrix(fs, path, node.name().c_str(), true);
      if ((m.rows == 1 && m.cols == 2) || (m.rows == 2 && m.cols == 1))
        wh = {m.at<double>(0), m.at<double>(1)};
    }
    if (wh.size() != 2 || !(wh[0] >= 1 && wh[1] >= 1) || wh[0] != std::floor(wh[0]) ||
        wh[1] != std::floor(wh[1])) {
      throw FileError(path, kBad);
    }
    return cv::Size(static_cast<int>(wh[0]), static_cast<int>(wh[1]));
  }
  const cv::FileNode w = fs["image_width"], h = fs["image_height"];
  if (w.empty() && h.empty()) return std::nullopt;
  if (!w.isInt() || !h.isInt() || static_cast<int>(w) <= 0 || static_cast<int>(h) <= 0) {
    throw FileError(path, "'image_width' and 'image_height' must both be positive integers");
  }
  return cv::Size(static_cast<int>(w), static_cast<int>(h));
}

cv::Size ImageSize(const cv::FileStorage& fs, const std::string& path, const OpenCvReadOptions& o) {
  const std::optional<cv::Size> in_file = FileImageSize(fs, path);
  const bool given = o.image_width > 0;
  const cv::Size option(o.image_width, o.image_height);
  if (in_file && given && *in_file != option) {
    throw FileError(path, "its image size " + std::to_string(in_file->width) + "x" +
                              std::to_string(in_file->height) + " differs from --image-size " +
                              std::to_string(option.width) + "x" + std::to_string(option.height));
  }
  if (in_file) return *in_file;
  if (given) return option;
  throw FileError(path,
                  "has no image size (no 'image_size', nor 'image_width' and 'image_height'; "
                  "OpenCV's stereo_calib sample writes none): give it with --image-size WxH");
}

// T in metres: --t-unit, else the file's T_unit, else from |T| (docs/formats.md).
Eigen::Vector3d TranslationMetres(const cv::FileStorage& fs, const std::string& path,
                                  const cv::Mat& t, const OpenCvReadOptions& o) {
  Eigen::Vector3d T(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  std::string unit = o.t_unit;
  const cv::FileNode file_unit = fs["T_unit"];
  if (unit.empty() && file_unit.isString()) {
    unit = static_cast<std::string>(file_unit);
    if (unit != "m" && unit != "mm")
      throw FileError(path, "'T_unit' must be m or mm, not '" + unit + "'");
  }
  if (unit.empty()) {
    const double b = T.norm();
    if (b > kMinMillimetresBaseline) {
      unit = "mm";
    } else if (b < kMaxMetresBaseline) {
      unit = "m";
    } else {
      throw FileError(path, "|T| = " + io_internal::FormatDouble(b) +
                                " could be metres or millimetres: give the unit with --t-unit "
                                "m|mm (|T| < 2 is taken as metres, |T| > 5 as millimetres)");
    }
  }
  return unit == "mm" ? Eigen::Vector3d(T / kMillimetresPerMetre) : T;
}

Rigid3 ReadRightFromLeft(const cv::FileStorage& fs, const std::string& path,
                         const OpenCvReadOptions& o) {
  const cv::Mat r = ReadMatrix(fs, path, "R", true);
  const cv::Mat t = ReadMatrix(fs, path, "T", true);
  if (t.total() != 3) throw FileError(path, "'T' must have 3 elements");
  Eigen::Matrix3d R;
  if (r.rows == 3 && r.cols == 3) {
    cv::cv2eigen(r, R);
  } else if (r.total() == 3) {
    cv::Mat rm;
    cv::Rodrigues(r.reshape(1, 3), rm);
    cv::cv2eigen(rm, R);
  } else {
    throw FileError(path, "'R' must be 3x3 (or a 3-vector Rodrigues rotation)");
  }
  R = io_internal::NearestRotation(R, path, "R");
  return Rigid3(R, TranslationMetres(fs, path, t, o));
}

Calibration ReadCalibration(const cv::FileStorage& fs, const std::string& path,
                            const OpenCvReadOptions& o) {
  const cv::Size size = ImageSize(fs, path, o);
  Calibration cal;
  const bool sample_layout = fs["M1"].empty() && !fs["camera_matrix"].empty();
  if (sample_layout) {
    cal.rig.left =
        ReadCamera(fs, path, {"camera_matrix", "distortion_coefficients", "", "the"}, size);
    cal.has_right = false;
    return cal;
  }
  cal.rig.left = ReadCamera(fs, path, {"M1", "D1", "lensmodel1", "left (M1 D1)"}, size);
  const bool has_m2 = !fs["M2"].empty();
  const bool has_rt = !fs["R"].empty() || !fs["T"].empty();
  if (has_m2 != has_rt) {
    throw FileError(path, has_m2 ? "has M2 but no 'R'/'T' (right_from_left)"
                                 : "has 'R'/'T' but no M2 D2 (right camera)");
  }
  cal.has_right = has_m2;
  if (cal.has_right) {
    cal.rig.right = ReadCamera(fs, path, {"M2", "D2", "lensmodel2", "right (M2 D2)"}, size);
    cal.rig.right_from_left = ReadRightFromLeft(fs, path, o);
  }
  return cal;
}

}  // namespace

void OpenCvReadOptions::Check() const {
  if (image_width < 0 || image_height < 0 || (image_width > 0) != (image_height > 0))
    throw InputError("--image-size: expected WxH with two positive integers");
  if (!(t_unit.empty() || t_unit == "m" || t_unit == "mm"))
    throw InputError("--t-unit must be m or mm, not '" + t_unit + "'");
}

Calibration ReadOpenCvYaml(const std::string& path, const OpenCvReadOptions& options) {
  options.Check();
  io_internal::ReadTextFile(path);  // clear errors for missing files and directories
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML)) {
      throw FileError(path, "OpenCV FileStorage cannot open it");
    }
  } catch (const cv::Exception& e) {
    throw FileError(path, std::string("malformed OpenCV YAML: ") + e.err);
  }
  try {
    return ReadCalibration(fs, path, options);
  } catch (const cv::Exception& e) {
    throw FileError(path, std::string("malformed OpenCV YAML: ") + e.err);
  }
}

}  // namespace stereocal
