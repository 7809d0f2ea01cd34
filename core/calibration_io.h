// Calibration files and the calibration folder (CALDIR, docs/formats.md):
//   CALDIR/left.cameramodel, right.cameramodel   mrcal format; right's extrinsics = right_from_left
//   CALDIR/calibration.json                      method, state, values, 1-sigma, covariance, ...
//   CALDIR/opencv.yml                            M1 D1 M2 D2 R T E F R1 R2 P1 P2 Q image_size
//   CALDIR/ros/left.yaml, ros/right.yaml         ROS camera_info
// Readers throw InputError("path: what is wrong"); writers refuse to overwrite without `force`.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration_json.h"
#include "core/camera_model.h"

namespace stereocal {

// --- mrcal optimization_inputs ------------------------------------------------------------
// One value of mrcal's optimization_inputs dict (the keyword arguments of mrcal.optimize()) as
// numpy stores it: a float64 / int32 array of any shape (row-major values), a bool, a string or
// an array of strings, or None.
struct NpyValue {
  enum class Type { kNone, kFloat64, kInt32, kBool, kString };
  Type type = Type::kNone;
  std::vector<size_t> shape;  // empty: a scalar
  std::vector<double> f64;
  std::vector<int32_t> i32;
  std::vector<bool> b;
  std::vector<std::string> strings;
  static NpyValue Float64(std::vector<double> values, std::vector<size_t> shape);
  static NpyValue Int32(std::vector<int32_t> values, std::vector<size_t> shape);
  static NpyValue Scalar(double value);
  static NpyValue Bool(bool value);
  static NpyValue String(std::string value);
  static NpyValue Strings(std::vector<std::string> values);  // shape (n,)
  static NpyValue None();
};
// The dict's entries in order.
using MrcalOptimizationInputs = std::vector<std::pair<std::string, NpyValue>>;
// The text mrcal's cameramodel.py stores as `'optimization_inputs': b'...'`: base85 of
// np.savez_compressed(**inputs), None stored as '' (_serialize_optimization_inputs).
std::string SerializeMrcalOptimizationInputs(const MrcalOptimizationInputs& inputs);

// What mrcal-calibrate-cameras adds to a .cameramodel beyond the camera: the solve the model came
// from (`optimization_inputs`, this camera's `icam_intrinsics` in it) and the
// `valid_intrinsics_region` (a closed contour in pixels). Both describe the camera with exactly
// `intrinsics`: a writer leaves them out for a camera whose intrinsics differ (e.g. a
// self-calibration started from this one), as mrcal says changed intrinsics invalidate them.
struct MrcalSolveRecord {
  std::string optimization_inputs;  // base85 text; empty: none
  int icam_intrinsics = -1;
  bool has_valid_intrinsics_region = false;  // an empty region (size 0) is also a region
  std::vector<Eigen::Vector2d> valid_intrinsics_region;
  std::vector<double> intrinsics;  // the camera the record describes
  bool Empty() const { return optimization_inputs.empty() && !has_valid_intrinsics_region; }
  bool Describes(const CameraModel& camera) const {
    return !Empty() && camera.intrinsics == intrinsics;
  }
};

// A stereo calibration (or a single camera when `has_right` is false) with its metadata.
struct Calibration {
  StereoRig rig;
  bool has_right = true;
  // Per camera (left, right): mrcal's record of the solve, written into the .cameramodel when it
  // still describes the camera (MrcalSolveRecord::Describes).
  std::array<MrcalSolveRecord, 2> mrcal_solve;
  // calibration.json contents (may be empty); ParseCalibrationInfo(info) is its typed view
  // (core/calibration_json.h).
  nlohmann::json info = nlohmann::json::object();
};

// --- mrcal .cameramodel -------------------------------------------------------------------
// mrcal's file stores `extrinsics` = rt_cam_ref (cam_from_ref). Written with 17 significant
// digits (mrcal's C writer keeps 6 decimals; ours must round-trip to 1e-12).
// The reader keeps `optimization_inputs` (as text, not decoded), `icam_intrinsics` and
// `valid_intrinsics_region` in `solve`; other keys are skipped.
struct MrcalCameraModel {
  CameraModel camera;
  Rigid3 cam_from_ref;
  MrcalSolveRecord solve;
};
MrcalCameraModel ReadMrcalCameraModel(const std::string& path);
void WriteMrcalCameraModel(const std::string& path, const CameraModel& camera,
                           const Rigid3& cam_from_ref, bool force,
                           const MrcalSolveRecord& solve = {});

// --- OpenCV stereo YAML (stereo_calib sample's layout, %YAML:1.0, opencv-matrix) ------------
// Reads M1 D1 (and M2 D2 R T when present; or the calibration sample's camera_matrix and
// distortion_coefficients) plus the image size; the rectification (R1 R2 P1 P2 Q) and E, F are
// derived on write (cv::stereoRectify, alpha 0). docs/formats.md gives the accepted size keys and
// the rule that tells T in millimetres from T in metres.
//
// What a file may not say for itself: OpenCV's stereo_calib sample writes no image size, and T is
// in the unit of the board's square size.
struct OpenCvReadOptions {
  int image_width = 0, image_height = 0;  // --image-size WxH; 0: the file's size
  std::string t_unit;  // --t-unit: "m", "mm", or "" (the file's T_unit, else |T|)
  void Check() const;  // InputError on a bad value
};
Calibration ReadOpenCvYaml(const std::string& path, const OpenCvReadOptions& options = {});
void WriteOpenCvYaml(const std::string& path, const Calibration& cal, bool force);

// --- ROS camera_info YAML (camera_calibration_parsers layout) -------------------------------
// distortion_model "plumb_bob" (5 coefficients) or "rational_polynomial" (8). Writing a stereo
// pair fills R (rectification) and P (projection, with Tx = -fx' * B for the right camera).
CameraModel ReadRosCameraInfo(const std::string& path);
void WriteRosCameraInfo(const std::string& left_path, const std::string& right_path,
                        const Calibration& cal, bool force);
// A stereo pair from two camera_info files written for a rectified pair: right_from_left =
// (R2^T R1, R2^T K2'^-1 P2[:,3]) from the rectification and projection matrices.
Calibration ReadRosStereoPair(const std::string& left_path, const std::string& right_path);

// --- Kalibr camchain YAML (read only) --------------------------------------------------------
// pinhole-radtan cameras; cam1's T_cn_cnm1 is right_from_left.
Calibration ReadKalibrCamchain(const std::string& path);

// --- CALDIR ---------------------------------------------------------------------------------
// Reads left/right .cameramodel and calibration.json (if present; InputError naming the key when
// a shared key has the wrong type, ParseCalibrationInfo).
Calibration ReadCalDir(const std::string& dir);
// Writes every file of a CALDIR. Refuses (InputError) when `dir` exists and is non-empty, unless
// `force`. Writes into a temporary sibling and renames, so a failure never leaves a CALDIR that
// looks valid. `extra_files` (name -> text, e.g. selfcal's epochs.csv) go into the same
// temporary folder, so they are in place when the CALDIR appears.
void WriteCalDir(const std::string& dir, const Calibration& cal, bool force,
                 const std::map<std::string, std::string>& extra_files = {});

enum class CalFormat { kCalDir, kMrcal, kOpenCv, kRos, kKalibr };
// Detects the format of PATH: a directory with left.cameramodel is a CALDIR (kCalDir), one with
// ROS left.yaml a camera_info pair (kRos); a file by its content
// (.cameramodel python-dict, %YAML:1.0 opencv-matrix, camera_info keys, Kalibr cam0/cam1 keys).
CalFormat DetectCalFormat(const std::string& path);
// Reads any of the above into a Calibration. A single .cameramodel or camera_info file gives a
// single-camera calibration; a folder with ros left.yaml/right.yaml gives the stereo pair.
Calibration ReadAnyCalibration(const std::string& path);
// The same with the options for an OpenCV YAML input (calibration_io_convert.cc).
Calibration ReadAnyCalibration(const std::string& path, const OpenCvReadOptions& opencv);

// --- stereocal convert ------------------------------------------------------------------------
struct ConvertOptions {
  std::string in;      // CALDIR or a file of any format above
  std::string out;     // CALDIR, a file, or a folder (mrcal/ros pairs)
  std::string to;      // "", "caldir", "mrcal", "opencv", "ros"; "" = from the output name
  std::string camera;  // "", "left", "right": write only that camera
  bool force = false;  // overwrite existing outputs
  // An OpenCV YAML input's image size and unit of T.
  OpenCvReadOptions opencv;
  void Check() const;  // InputError on a bad value
};
// Reads options.in and writes options.out; returns the paths written.
std::vector<std::string> ConvertCalibration(const ConvertOptions& options);

}  // namespace stereocal
