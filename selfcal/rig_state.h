// The rig state both self-calibrations estimate (RigState; SRE all of it, the epipolar method the
// rotation, the focal ratio and the right principal point: docs/selfcal.md, docs/epipolar.md): both
// cameras' intrinsics, the right camera's rotation relative to the left one, and the direction of
// the baseline with its length held at the measured value. Parameters are addressed by name
// ("left.fx", "yaw", "ty"), never by bare index; parameter blocks and offsets are named below.
//
// Rotation: left_from_right rotation R_lr = Ry(yaw) Rx(pitch) Rz(roll) in the left camera frame
// (x right, y down, z forward): yaw turns the right camera's optical axis about the vertical
// (image y) axis (the toe-in, "relative yaw"), pitch about the baseline (image x) axis, roll about
// the optical axis. Radians.
// Baseline: centre of the right camera in the left camera frame c_r = (s sqrt(B^2 - ty^2 - tz^2),
// ty, tz) with B the fixed baseline length and s the sign of its x component (+1 for a right
// camera on the right). ty, tz in metres. right_from_left = (R_lr^T, -R_lr^T c_r).
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/camera_model.h"

namespace stereocal::selfcal {

// Parameter blocks, in the order the solver passes them to Ceres.
enum Block : int {
  kLeftIntrinsics = 0,
  kRightIntrinsics = 1,
  kRotation = 2,
  kBaselineDir = 3,
  kTiming = 4,
  kRightWarp = 5
};
constexpr int kNumBlocks = 6;
// Offsets inside kRotation, kBaselineDir and kTiming.
enum RotationOffset : int { kRoll = 0, kPitch = 1, kYaw = 2 };
enum BaselineOffset : int { kTy = 0, kTz = 1 };
// Time offsets (seconds): nav_dt, the navigation's clock error (the pose at an image's time t is
// the navigation's at t + nav_dt); right_dt, the right camera's exposure delay after the left
// one beyond what its time stamp says (the right image shows the rig at t + nav_dt + right_dt).
// Both 0 and held unless --free names them; no rig parameter, so FromRig/ToRig leave them 0.
enum TimingOffset : int { kNavDt = 0, kRightDt = 1 };
// The right image's vertical saddle c ("right.vertical_saddle", the simulator's
// ImageSpec::right_vertical_saddle): right pixel (u, v) shows the ray the lens model gives at
// (u, v - c fy x y), x = (u - cx) / fx, y = (v - cy) / fy (the pixel's normalised coordinates
// after distortion, right intrinsics). A residual warp of the rectified images that no lens model
// represents: a nuisance of the solve, never written into the camera models (ToRig drops it).
enum RightWarpOffset : int { kVerticalSaddle = 0 };

// The blocks that are no rig parameter (the time offsets, the right image's warp): no camera model
// holds them, and the epipolar method does not estimate them.
inline bool IsNuisanceBlock(int block) { return block == kTiming || block == kRightWarp; }

struct RigState {
  LensModel lens = LensModel::kOpenCV5;
  int width = 0, height = 0;
  std::vector<double> left, right;  // NumIntrinsics(lens) each, mrcal order
  double rotation[3] = {0, 0, 0};   // roll pitch yaw, radians
  double baseline_dir[2] = {0, 0};  // ty tz, metres
  double baseline_length = 0;       // B, metres (held fixed)
  double baseline_sign = -1;        // s
  double timing[2] = {0, 0};        // nav_dt, right_dt (seconds)
  double right_warp[1] = {0};       // right.vertical_saddle c (RightWarpOffset)

  static RigState FromRig(const StereoRig& rig);
  StereoRig ToRig() const;

  int num_intrinsics() const { return NumIntrinsics(lens); }
  int BlockSize(int block) const;
  double* BlockData(int block);
  const double* BlockData(int block) const;
};

// One named scalar parameter: its block and offset.
struct ParamRef {
  std::string name;  // "left.fx", "right.k3", "roll", "pitch", "yaw", "ty", "tz", "nav_dt"
  int block = 0;
  int offset = 0;
};

// All parameters of a state's lens model, in block order.
std::vector<ParamRef> AllParams(LensModel lens);
std::optional<ParamRef> FindParam(LensModel lens, const std::string& name);
double GetParam(const RigState& s, const ParamRef& p);
void SetParam(RigState* s, const ParamRef& p, double v);
// "left fx", "relative yaw", "baseline y" for reports.
std::string DisplayName(const std::string& name);

// The one --free vocabulary of both methods: a comma-separated list of tokens, applied left to
// right; a name or group means the same coordinates in both methods, and a method refuses
// (InputError naming the coordinate) what it cannot estimate:
//   default      the method's default set (SRE: the thesis's fx fy cx cy k1 k2 k3 of each camera
//                the lens model has, roll pitch yaw ty tz, right.vertical_saddle; epipolar: roll
//                pitch yaw right.focal_ratio)
//   all          every parameter the method estimates (SRE: every rig parameter incl. p1 p2 and
//                k4..k6 and the right image's saddle, not the time offsets; epipolar: its six)
//   rotation     roll pitch yaw;  baseline  ty tz (the baseline direction)
//   extrinsics   rotation + baseline (roll pitch yaw ty tz; the epipolar method refuses ty tz)
//   timing       nav_dt right_dt (time offsets, only when named: see TimingOffset)
//   right.vertical_saddle  the right image's residual warp (RightWarpOffset; SRE only, in its
//                default and all sets; not in the "right" group, which is the camera's)
//   intrinsics, distortion, left, right: groups of camera parameters;
//   right.principal_point  right.cx right.cy
//   left.fx, yaw, right.focal_ratio, ...   one parameter;  fx (no camera) both cameras' fx
//   -TOKEN       removes what TOKEN names (e.g. "default,-right.k3")
// Throws InputError naming an unknown token, a refused coordinate or an empty result.
struct FreeCoordinates {
  std::string method;                 // as --method spells it
  std::vector<std::string> names;     // every coordinate it can estimate, in its state order
  std::vector<std::string> all;       // "all"
  std::vector<std::string> defaults;  // "default"
  std::string example;                // named in the errors
};
std::vector<std::string> ParseFree(const FreeCoordinates& method, LensModel lens,
                                   const std::string& spec);
// The SRE method's coordinates: the lens model's rig parameters, the time offsets and the right
// image's vertical saddle.
FreeCoordinates SreFreeCoordinates(LensModel lens);
// ParseFree for the SRE method.
std::vector<std::string> ParseFreeParams(LensModel lens, const std::string& spec);

// Documented default prior sigmas (docs/selfcal.md): how far a sea rig may plausibly drift from
// its onshore reference. Remounting moves the extrinsics (0.2 deg, 1 cm), temperature the focal
// length (0.5 %); principal point (0.1 px) and distortion (k1 0.002, k2 0.005, k3 0.01) belong to
// the lens-sensor assembly and barely move. The right principal point is degenerate with the
// relative yaw to first order (both shift the disparity), so its prior decides how well yaw is
// separated. They are added in quadrature to the reference's own 1-sigma.
double DefaultDriftSigma(const std::string& name, const RigState& reference);

// Where a camera was when it took an image: the left camera's pose in the navigation frame
// (from the own-ship navigation and body_from_cam0). The right camera follows through the rig.
struct EpochPose {
  Eigen::Matrix3d nav_from_left_rot = Eigen::Matrix3d::Identity();
  Eigen::Vector3d left_in_nav = Eigen::Vector3d::Zero();  // camera centre, metres (local NED)
  // The left camera's motion at that time, in the navigation frame (for the time offsets, to
  // first order: the pose dt later is Exp(angular_velocity dt) R, centre + velocity dt).
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s
};

// One image observation of a landmark.
struct ObsGeometry {
  int camera = 0;  // 0 left, 1 right
  int epoch = 0;   // index of the stereo epoch (its navigation correction block)
  EpochPose pose;
  Eigen::Vector2d q = Eigen::Vector2d::Zero();  // pixel
};

// rad <-> deg helpers for reports.
constexpr double kRadToDeg = 57.29577951308232;

}  // namespace stereocal::selfcal
