// Simulated sessions: renders a scenario into a session folder (core/session.h) plus truth/.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "sim/scenario.h"

namespace stereocal::sim {

struct SimulateOptions {
  std::string out;  // session folder
  uint64_t seed = 1;
  int frames = -1;         // > 0: render only the first `frames` frames (shortens the sequence)
  bool force = false;      // replace an existing non-empty folder
  int threads = 0;         // 0: hardware concurrency
  bool progress = true;    // frames done / total and ETA on stderr
  bool plan_only = false;  // compute poses and target visibility only; write nothing
  void Check() const;      // throws InputError
};

struct SimulateSummary {
  int frames = 0;
  double render_seconds = 0;  // rendering + writing the images (excludes set-up)
  double setup_seconds = 0;   // textures and per-camera rays
  double pairs_per_second = 0;
  int target_frames_in_view = 0;  // frames with the target boat's hull centre in the left image
  double target_min_range_m = 0, target_max_range_m = 0;  // over those frames
};

// Onshore board poses (cam0_from_board), `count` of them, deterministic in `seed`: distances
// log-uniform in [min, max], tilt up to max_tilt, board centres spread over a 3 x 3 grid of the
// image so that the corners of the imager are covered; every corner of the board (incl. its white
// border) lies `margin_px` inside both images.
std::vector<Rigid3> GenerateBoardPoses(const Scenario& s, uint64_t seed);

// Projects and accepts only points really in view: inside the image and on the monotonic side of
// the distortion (a far off-axis point can fold back into the image through the polynomial).
bool ProjectVisible(const CameraModel& camera, const Eigen::Vector3d& p_cam, Eigen::Vector2d* q);

SimulateSummary Simulate(const Scenario& scenario, const SimulateOptions& options);

}  // namespace stereocal::sim
