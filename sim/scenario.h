// Scenario description of the simulator (docs/scenario-format.md documents every key).
// A preset is just a scenario file (scenarios/<name>.yaml); every preset includes the one shared
// base rig (scenarios/rig.yaml) and may perturb it.
//
// World frame: local NED (x north, y east, z down) around `origin`; the sea surface is z = 0.
// Onshore sessions use the same frame with a static rig (ownship pose constant).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"

namespace stereocal::sim {

// Piecewise-linear track through waypoints plus a sinusoidal seaway motion on top.
struct Waypoint {
  double t_s = 0;
  Eigen::Vector3d ned_m = Eigen::Vector3d::Zero();
  std::optional<double> yaw_deg;  // heading; when absent, the course over ground is used
};

struct Trajectory {
  std::vector<Waypoint> waypoints;
  double roll_amp_deg = 0, roll_period_s = 7;
  double pitch_amp_deg = 0, pitch_period_s = 5;
  double heave_amp_m = 0, heave_period_s = 4;
  double yaw_amp_deg = 0, yaw_period_s = 11;  // small heading oscillation (steering)

  // nav_from_body at t (seconds from the session start). Before the first / after the last
  // waypoint the track holds its end positions.
  Rigid3 NavFromBody(double t_s) const;
  Eigen::Vector3d Position(double t_s) const;  // without heave
  double Heading(double t_s) const;            // radians, without the oscillation
};

// First-order Gauss-Markov error (stationary, std `gm_sigma`, correlation time `gm_tau_s`) plus
// white noise `white`, per axis.
struct ErrorModel {
  Eigen::Vector3d gm_sigma = Eigen::Vector3d::Zero();
  double gm_tau_s = 60;
  Eigen::Vector3d white = Eigen::Vector3d::Zero();
};

// Navigation errors a Gauss-Markov model does not make, each measured on a real recording
// (docs/real-data.md; keys in docs/scenario-format.md "nav_error"). All 0 = off.
struct NavSystematics {
  // Reported displacement from the track's first sample = (1 + scale) x the true one (a velocity
  // scale error integrated into the positions).
  double position_scale = 0;
  // GNSS position steps (a fix-mode change): a Poisson process of this rate; each step adds a
  // N(0, step_sigma_m) offset per axis (north, east, down) that stays (a random walk of jumps).
  double step_rate_hz = 0;
  Eigen::Vector3d step_sigma_m = Eigen::Vector3d::Zero();
  double heading_drift_deg_per_s = 0;  // yaw error growing linearly from the first sample
  // Reported attitude = R0 Exp((1 + scale) Log(R0^T R)): every rotation from the first sample
  // scaled (a gyro scale factor).
  double attitude_increment_scale = 0;
  double timestamp_jitter_ms = 0;  // each nav stamp + uniform(-j, +j) (not in the data)
};

struct BoxSpec {
  Eigen::Vector3d center_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Ones();  // along the box's x (yaw direction), y, z
  double yaw_deg = 0;
  std::string texture = "facade";  // facade | concrete | container | hull | asphalt | foliage
  double texel_m = 0.04;
  int seed = 0;
};

// Vertical AprilTag board (tag36h11) facing the heading `facing_deg` (its printed side's normal).
struct TagBoardSpec {
  Eigen::Vector3d center_ned_m = Eigen::Vector3d::Zero();
  double facing_deg = 180;
  int cols = 1, rows = 1;
  double tag_size_m = 1.0;  // edge of the black square (libapriltag's tag size)
  double gap_m = 0.3;       // white gap between tags (also the outer white margin)
  int first_id = 0;
};

struct SeaSpec {
  bool enabled = true;
  double albedo = 0.16;         // base brightness of the water (0..1)
  double wave_contrast = 0.07;  // relative brightness modulation of the waves
  double wave_length_m = 3.0;
  double wave_speed_mps = 1.2;
  double glint_rate = 1.0;  // 0 = no glints; 1 = default density of sun glints
};

struct SkySpec {
  double horizon = 0.90;  // brightness at the horizon
  double zenith = 0.60;   // brightness straight up
  double cloud_contrast = 0.06;
  Eigen::Vector2d wind_mps = Eigen::Vector2d(4.0, 1.5);  // cloud motion (north, east)
  double cloud_height_m = 1500;
};

struct GroundSpec {
  bool enabled = false;
  double down_m = 0;  // ground plane z (NED down)
  double texel_m = 0.03;
  int seed = 0;
};

struct BoardSpec {
  std::string type = "chessboard";  // chessboard | apriltag-grid
  int cols = 20, rows = 10;         // squares (chessboard) or tags (apriltag-grid)
  double square_m = 0.15;           // square, or tag edge length
  double tag_spacing = 0.25;        // apriltag-grid: gap as a fraction of the tag size
  double border_m = 0.15;           // white margin around the pattern
  int first_id = 0;
};

struct OnshoreSpec {
  int poses = 40;
  double min_distance_m = 4, max_distance_m = 25;
  double max_tilt_deg = 45;
  double max_roll_deg = 10;  // in-plane rotation
  double margin_px = 12;     // every board corner (incl. border) this far inside both images
  BoardSpec board;
};

struct TargetSpec {
  std::string name = "target0";
  Eigen::Vector3d size_m = Eigen::Vector3d(5.0, 2.0, 1.5);
  Eigen::Vector3d antenna_m = Eigen::Vector3d(0.5, 0.0, -2.0);  // boat frame, from hull centre
  Trajectory trajectory;                                        // hull box centre
  int seed = 7;
};

struct ImageSpec {
  int supersample = 2;         // n x n samples per pixel
  double blur_sigma_px = 0.5;  // optical blur (Gaussian)
  double read_noise_dn = 1.5;  // Gaussian read noise, 8-bit DN
  double exposure = 1.0;       // scales scene brightness before quantisation
  int png_compression = 1;
  // The right image's content displaced vertically by c f y_n x_n (normalised coordinates of the
  // true right model): a residual the lens model cannot represent, shaped like the x y saddle of
  // a real rectification (docs/real-data.md, "The epipolar yaw"). truth/ does not contain it.
  double right_vertical_saddle = 0;
};

struct TimingSpec {
  int64_t start_ns = 1'700'000'000'000'000'000;
  double frame_rate_hz = 1.0;
  int frames = 100;
  double nav_rate_hz = 50;
  double target_rate_hz = 10;      // target GNSS rate
  double nav_clock_offset_ms = 0;  // nav timestamps = true time + offset
  double right_delay_ms = 0;       // cam1 timestamp minus cam0 timestamp
  // cam1 exposes this much after cam0 (rendered at that time; the timestamps do not show it)
  double right_exposure_delay_ms = 0;
  double margin_s = 5;  // nav/target tracks extend this far beyond the images
  // Per-frame jitter, each uniform(-j, +j) and drawn from the session seed (TimingDraws):
  double frame_jitter_ms = 0;           // frame i exposes and is stamped at i / rate + jitter
  double right_stamp_jitter_ms = 0;     // cam1's stamp only (the exposure is the left one's)
  double right_exposure_jitter_ms = 0;  // cam1's exposure only (the stamp does not show it)
};

// The per-frame draws of TimingSpec's jitters (seconds; empty = none). The simulator draws them
// from the session seed (internal::DrawTimingJitter) before anything uses FrameTime.
struct TimingDraws {
  std::vector<double> frame_s, right_stamp_s, right_exposure_s;
};

struct RigSpec {
  std::string name = "sim-rig";
  int width = 1224, height = 1024;
  LensModel lens = LensModel::kOpenCV5;
  std::vector<double> left, right;  // intrinsics, mrcal order
  double baseline_m = 1.8;
  double relative_yaw_deg = 2.0;  // toe-in: both cameras turned towards each other
  double relative_pitch_deg = 0;
  double relative_roll_deg = 0;
  Rigid3 body_from_cam0;
};

// How the session's rig differs from the base rig (remounting, temperature).
struct RigPerturbation {
  double right_yaw_deg = 0, right_pitch_deg = 0, right_roll_deg = 0;
  double right_focal_scale = 1.0;
  double left_focal_scale = 1.0;
};

struct Scenario {
  std::string path;  // the scenario file
  std::string name;
  std::string description;
  std::string kind = "sea";  // sea | onshore
  RigSpec rig;
  RigPerturbation perturbation;
  double origin_lat_deg = 63.4340, origin_lon_deg = 10.3950, origin_alt_m = 0;
  TimingSpec timing;
  ImageSpec image;
  Trajectory ownship;
  ErrorModel nav_position_error;  // metres, N/E/D
  ErrorModel nav_attitude_error;  // degrees, roll/pitch/yaw
  NavSystematics nav_systematics;
  ErrorModel target_position_error;
  SeaSpec sea;
  SkySpec sky;
  GroundSpec ground;
  std::vector<BoxSpec> boxes;
  std::vector<TagBoardSpec> tag_boards;
  std::vector<TargetSpec> targets;
  OnshoreSpec onshore;
  int depth_every = 1;  // write truth depth for every n-th frame
  bool write_right_depth = false;

  // The true rig of this session (base rig + perturbation).
  StereoRig TrueRig() const;
  TimingDraws timing_draws;
  double FrameTime(int i) const {
    const double jitter = static_cast<size_t>(i) < timing_draws.frame_s.size()
                              ? timing_draws.frame_s[static_cast<size_t>(i)]
                              : 0.0;
    return i / timing.frame_rate_hz + jitter;
  }
};

// Reads and validates a scenario file. Unknown keys, wrong types and impossible values throw
// InputError("FILE:LINE: KEY: what is wrong").
Scenario LoadScenario(const std::string& path);

// The error magnitudes measured on KITTI drive 0005 (docs/real-data.md; values and sources in
// docs/scenario-format.md "Real-data errors"), set on a sea scenario: `simulate
// --realistic-errors`. Throws InputError for an onshore scenario (no navigation, static rig).
void ApplyRealisticErrors(Scenario* s);

// scenarios/<name>.yaml: $STEREOCAL_SCENARIOS, then <exe>/../../scenarios, <exe>/../scenarios,
// then the source tree compiled in. Throws InputError listing the places searched.
std::string FindPreset(const std::string& name, const std::string& exe_path = "");

// The board's right_from_left from a toe-in description (see docs/scenario-format.md).
Rigid3 RightFromLeft(double baseline_m, double relative_yaw_deg, double relative_pitch_deg,
                     double relative_roll_deg);

}  // namespace stereocal::sim
