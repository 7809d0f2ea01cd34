// Reference (onshore) calibration: board detection -> Zhang's closed form -> mrcal or OpenCV
// refinement -> CALDIR. See docs/reference-calibration.md.
//
//   ReferenceCalibrator calibrator(options);
//   ReferenceCalibration result = calibrator.CalibrateSession("SESSION");
//   WriteReferenceCalibration("CALDIR", result, /*force=*/false);
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/lens_model.h"
#include "zhang/board.h"
#include "zhang/detection.h"
#include "zhang/problem.h"

namespace stereocal::zhang {

enum class Backend { kMrcal, kOpenCv };
Backend BackendFromName(const std::string& name);  // "mrcal" | "opencv"; throws InputError
std::string BackendName(Backend b);

struct ReferenceCalibrationOptions {
  Backend backend = Backend::kMrcal;
  LensModel lens = LensModel::kOpenCV5;
  std::optional<BoardSpec> board;  // default: session.yaml `target`
  DetectionOptions detection;
  bool single = false;                      // calibrate cam0 only, even in a stereo session
  std::optional<double> pair_tolerance_ms;  // stereo pairing; default: session.yaml's, else 2 ms
  int min_views = 3;                        // per camera, images showing the board
  // A solve whose RMS exceeds this did not converge to a calibration (RuntimeFailure).
  double max_rms_px = 5.0;
  // Stereo with a nominal baseline in session.yaml: a solved baseline off by more than this
  // fraction means the board's square size does not match the images (InputError).
  double max_baseline_mismatch = 0.25;
  bool outlier_rejection = true;    // mrcal
  bool optimize_board_warp = true;  // mrcal
  bool opencv_fix_intrinsics_in_stereo = false;
  bool radial_only = false;  // opencv: p1 = p2 = k3 = 0 (see BackendOptions)
  bool verbose = false;      // progress on stderr
  void Check() const;
};

// One camera's images (listed, with time stamps used to pair the cameras' views).
struct CameraImages {
  std::vector<ImageInput> images;
  int expected_width = 0, expected_height = 0;  // from session.yaml; 0: not checked
};

struct ReferenceCalibration {
  Calibration calibration;  // rig (+ has_right) and info = calibration.json
  BoardSpec board;
  std::vector<ImageDetection> detections;  // every image of every camera (corners.vnl)
  // The solved problem (observations with their outlier marks, frames), for ComputeCovariance
  // and ProjectionCovariance.
  Problem problem;
  Solution solution;
};

class ReferenceCalibrator {
 public:
  explicit ReferenceCalibrator(ReferenceCalibrationOptions options);

  // Reads the session with core's Session::Open; stereo unless the session has one camera or
  // options.single. Throws InputError / RuntimeFailure (see docs/reference-calibration.md).
  ReferenceCalibration CalibrateSession(const std::string& session_dir) const;

  // The same on explicit image lists (1 or 2 cameras; frames paired by equal t_ns).
  // `nominal_baseline_m` (optional) enables the square-size check.
  ReferenceCalibration Calibrate(const std::vector<CameraImages>& cameras, const BoardSpec& board,
                                 std::optional<double> nominal_baseline_m = std::nullopt,
                                 const std::string& source = "") const;

  // From detections already made (per camera; frames paired by equal t_ns). `expected_size`
  // (width, height; optional) is checked against every image.
  ReferenceCalibration CalibrateDetections(
      const std::vector<std::vector<ImageDetection>>& per_camera, const BoardSpec& board,
      std::optional<double> nominal_baseline_m = std::nullopt, const std::string& source = "",
      const int* expected_size = nullptr) const;

 private:
  ReferenceCalibrationOptions options_;
};

// Writes CALDIR through core's WriteCalDir, then CALDIR/corners.vnl.
void WriteReferenceCalibration(const std::string& caldir, const ReferenceCalibration& result,
                               bool force);

// Covariance of the solved state, s^2 (J^T J)^-1 with J the Jacobian of the inlier reprojection
// residuals with respect to [intrinsics of each camera, right_from_left rt, frame rt..., board
// warp when the solve freed it] and s^2 = |r|^2 / (m - n) the residual variance per coordinate.
// Returns the block for the intrinsics and extrinsics and their names. Exposed for tests.
struct StateCovariance {
  std::vector<std::string> names;
  Eigen::VectorXd values;
  Eigen::MatrixXd covariance;
  double noise_sigma_px = 0;
};
StateCovariance ComputeCovariance(const Problem& problem, const Solution& solution);

// Projection uncertainty of a point fixed in space, by mrcal's method
// (mrcal.projection_uncertainty(), docs/reference-calibration.md "Projection uncertainty"): the
// point at `range_m` along the ray of `pixel` in camera `camera` (0 left, 1 right; an infinite
// range is a direction, which only rotations move) is expressed in every frame's board
// coordinates, carried back to the reference through the frames and averaged, then into the
// camera through right_from_left and projected. The full state covariance of ComputeCovariance
// (intrinsics, right_from_left, every frame; s^2 (J^T J)^-1) propagated through that map gives
// the pixel's 2x2 covariance. InputError for a camera the problem does not have or a pixel
// outside the lens model's domain.
struct ProjectionQuery {
  int camera = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double range_m = 0;  // > 0; std::numeric_limits<double>::infinity() for a direction
};
std::vector<Eigen::Matrix2d> ProjectionCovariance(const Problem& problem, const Solution& solution,
                                                  const std::vector<ProjectionQuery>& queries);
// sqrt of the larger eigenvalue of a 2x2 covariance: the 1-sigma in its worst direction, px
// (mrcal's 'worstdirection-stdev').
double WorstDirectionStdev(const Eigen::Matrix2d& covariance);

}  // namespace stereocal::zhang
