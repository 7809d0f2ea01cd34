// Helpers shared by the calibration-file readers and writers (calibration_io*.cc). Not a public
// header: other modules use core/calibration_io.h.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/yaml_reader.h"

namespace stereocal::io_internal {

// "%.17g": the shortest printf format that round-trips every double exactly.
std::string FormatDouble(double v);

// Whole file as text; InputError "path: cannot open" / "is a directory" / "does not exist".
std::string ReadTextFile(const std::string& path);

// CameraModel::Check() with the std::invalid_argument turned into InputError("path: what").
void CheckCamera(const CameraModel& camera, const std::string& path, const std::string& which);

// The rotation nearest to R (SVD, U V^T). Files store rotations with ~1e-7..1e-16 of
// non-orthonormality; a quaternion made from a non-orthonormal matrix depends on which elements
// the conversion looks at, the nearest rotation does not. InputError("path: 'what' is not a
// rotation") when |R^T R - I| > 1e-5 or det < 0.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& R, const std::string& path,
                                const std::string& what);

// Texts of the single-file formats, so WriteCalDir can write them all into its temporary folder.
// `solve` is written only when it describes `camera` (MrcalSolveRecord::Describes).
std::string MrcalCameraModelText(const CameraModel& camera, const Rigid3& cam_from_ref,
                                 const std::string& note, const MrcalSolveRecord& solve = {});
std::string OpenCvYamlText(const Calibration& cal);
// ROS camera_info of one camera with rectification R (3x3) and projection P (3x4).
std::string RosCameraInfoText(const CameraModel& camera, const std::string& camera_name,
                              const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P);
// Left and right camera_info texts (stereo: R1/P1, R2/P2 of the rectification; mono: R = I,
// P = [K | 0]).
void RosCameraInfoTexts(const Calibration& cal, std::string* left, std::string* right);

// The YAML calibration files (ROS camera_info, Kalibr camchain), defined in
// calibration_io_ros.cc: the file through YamlNode ("malformed YAML at line N"), a required child
// (a missing one named with the parent's line), a sequence of numbers, and a camera from K and
// its distortion coefficients (skew and a non-camera K refused, the lens model by count).
YamlNode LoadYaml(const std::string& path);
YamlNode Require(const YamlNode& parent, const char* key);
std::vector<double> NumberSeq(const YamlNode& n);
CameraModel CameraFromK(const Eigen::MatrixXd& K, const std::vector<double>& distortion, int width,
                        int height, const std::string& path, const std::string& key);

}  // namespace stereocal::io_internal
