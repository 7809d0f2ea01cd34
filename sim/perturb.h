// `stereocal perturb`: a session whose right camera was turned about its own centre and whose
// right focal length was scaled by a known amount, made from a real rectified (distortion-free)
// session by warping its right images with the exact homography of that change, with the changed
// calibration as truth/ (docs/session-format.md). It gives real recordings a known answer for the
// self-calibrations (docs/real-data.md).
//
// Sign convention (calibration.json's relative_deg: left_from_right = Ry(yaw) Rx(pitch) Rz(roll)):
// the turn D = Ry(yaw) Rx(pitch) Rz(roll) is applied about the right camera's own axes,
//   left_from_right' = left_from_right * D,
// so a rig with left_from_right = I (a rectified pair) gets relative_deg = (roll, pitch, yaw)
// exactly, and any rig gets them added to first order. A positive yaw turns the right camera
// towards its +x (to the right): scene points move left in the right image and disparities grow
// by f * yaw.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/camera_model.h"

namespace stereocal::sim {

struct PerturbOptions {
  std::string session;  // input session (rectified or distortion-free images)
  std::string out;      // session to write
  std::string cal;      // CALDIR of the input session (its reference calibration)
  Eigen::Vector3d right_rotation_deg = Eigen::Vector3d::Zero();  // roll, pitch, yaw
  double right_focal_scale = 1.0;  // fx, fy of the right camera times this
  bool force = false;
  int threads = 0;     // 0: all cores
  void Check() const;  // InputError naming the option
};

// D = Ry(yaw) Rx(pitch) Rz(roll), radians: the changed right camera's axes in the old right frame.
Eigen::Matrix3d RightTurn(const Eigen::Vector3d& roll_pitch_yaw);

// The changed rig: the right camera turned by RightTurn about its centre, fx and fy scaled.
StereoRig PerturbRig(const StereoRig& rig, const Eigen::Vector3d& roll_pitch_yaw,
                     double focal_scale);

// Old right pixel -> changed right pixel, H = K' D^T K^-1 (K' the scaled K): exact for a
// distortion-free camera, since a turn about the centre moves every ray alike.
Eigen::Matrix3d PerturbHomography(const CameraModel& right, const Eigen::Vector3d& roll_pitch_yaw,
                                  double focal_scale);

struct PerturbSummary {
  int right_images = 0;
  Eigen::Matrix3d homography = Eigen::Matrix3d::Identity();
  std::string source;  // the session.yaml `source` line written
};

// Writes options.out: right images warped, truth/left.cameramodel and truth/right.cameramodel =
// the changed calibration, everything else hard-linked (copied across file systems), session.yaml
// with a `source` line saying what was applied, written last. InputError (exit 2) when the
// calibration has lens distortion, when its image size differs from the session's, or when
// options.out exists and is not empty without `force`.
PerturbSummary PerturbSession(const PerturbOptions& options);

}  // namespace stereocal::sim
