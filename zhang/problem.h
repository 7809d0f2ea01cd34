// The board-calibration problem both refinement backends solve, and its solution. Internal to
// zhang/ (the public entry point is reference_calibrator.h).
//
// Frames are board poses (one per time stamp); cam0 is the reference, so a frame's pose is
// ref_from_board = cam0_from_board and cam1 sees it through right_from_left.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "zhang/board.h"

namespace stereocal::zhang {

struct Observation {
  int camera = 0;  // 0 left / reference, 1 right
  int frame = 0;   // index into Problem::frame_t_ns
  std::string path;
  std::vector<int> ids;                 // board point indices
  std::vector<Eigen::Vector2d> pixels;  // observed corners
  std::vector<bool> outlier;            // set by the solve
};

struct Problem {
  BoardSpec board;
  std::vector<Eigen::Vector3d> object_points;  // board.ObjectPoints()
  int num_cameras = 1;
  int width[2] = {0, 0}, height[2] = {0, 0};
  std::vector<int64_t> frame_t_ns;
  std::vector<Observation> observations;
};

struct Solution {
  std::array<CameraModel, 2> camera;
  Rigid3 right_from_left;
  std::vector<Rigid3> ref_from_board;  // per frame
  double board_warp[2] = {0, 0};       // mrcal's calobject_warp (x2, y2), metres; 0 for OpenCV
  bool board_warp_solved = false;      // the warp was a free parameter of the solve
  double backend_rms_px = 0;           // the RMS the backend itself reports
  std::map<std::string, double> stage_seconds;
  std::vector<std::string> stage_order;
  nlohmann::json backend_info = nlohmann::json::object();
  // mrcal backend: the final solve as mrcal's optimization_inputs (SerializeMrcalOptimizationInputs
  // text); empty for OpenCV, whose solve has no mrcal problem to record.
  std::string mrcal_optimization_inputs;
};

// Board point in the board frame including mrcal's board warp (mrcal's definition:
//   z += warp_x2 (1 - u^2) + warp_y2 (1 - v^2), u, v the grid indices scaled to [-1, 1]).
Eigen::Vector3d WarpedBoardPoint(const Problem& problem, int id, const double* warp);
// d z / d(warp x2, y2) of board point `id`: (1 - u^2, 1 - v^2); zero for a board mrcal does not
// model as a grid.
Eigen::Vector2d BoardWarpBasis(const Problem& problem, int id);

// Pixel of board point `id` of `obs` under the solution; false outside the lens model's domain.
bool ProjectObservation(const Problem& problem, const Solution& sol, const Observation& obs, int id,
                        Eigen::Vector2d* q);

// Per-backend solves. Throw RuntimeFailure when the solve fails.
struct BackendOptions {
  LensModel lens = LensModel::kOpenCV5;
  bool outlier_rejection = true;    // mrcal only (OpenCV has none)
  bool optimize_board_warp = true;  // mrcal only, as mrcal-calibrate-cameras does by default
  bool opencv_fix_intrinsics_in_stereo = false;  // stereoCalibrate CALIB_FIX_INTRINSIC
  // Tangential p1 p2 (and k3) held at 0: the radial-only model BoofCV and others fit.
  // OpenCV only (CALIB_ZERO_TANGENT_DIST | CALIB_FIX_K3); mrcal cannot hold single parameters.
  bool radial_only = false;
  bool verbose = false;
};
Solution SolveMrcal(Problem* problem, const Solution& seed, const BackendOptions& options);
Solution SolveOpenCv(Problem* problem, const Solution& seed, const BackendOptions& options);

}  // namespace stereocal::zhang
