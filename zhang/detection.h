// Board detection in images and the corners cache (CALDIR/corners.vnl).
//
// Chessboards: OpenCV findChessboardCornersSB (default) or the classic findChessboardCorners,
// both refined by cornerSubPix (winSize (5,5), i.e. a 11x11 pixel window, 30 iterations / eps 0.1:
// the settings of OpenCV's own calibration test, whose published figures they reproduce on
// tests/data/opencv_stereo_chess and a literal 5x5 window does not: docs/reference-calibration.md).
// AprilTag grids:
// libapriltag. Images are processed in parallel (one detector per worker).
//
// corners.vnl is the corners cache `mrcal-calibrate-cameras --corners-cache` reads:
//   # filename x y level
//   /abs/path/img.png 123.4 456.7 0      one line per grid point, mrcal's grid order
//   /abs/path/img.png - - -              a grid point not seen (partial AprilTag boards)
//   /abs/path/other.png - - -            an image without a board (one line)
// so mrcal's own tool can be run on exactly these detections.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "zhang/board.h"

namespace stereocal::zhang {

enum class Detector { kSectorBased, kClassic };      // chessboard detectors ("sb", "classic")
Detector DetectorFromName(const std::string& name);  // throws InputError
std::string DetectorName(Detector d);

// Sub-pixel refinement of chessboard corners after cv::cornerSubPix: none ("cornersubpix") or the
// blurred-corner model fit of saddle_refine.h ("saddle"). "auto": saddle after the SB detector,
// cornerSubPix alone after the classic one (OpenCV's own recipe, whose published answers the
// classic detector reproduces).
enum class Refinement { kAuto, kCornerSubPix, kSaddle };
Refinement RefinementFromName(const std::string& name);    // throws InputError
Refinement EffectiveRefinement(Detector d, Refinement r);  // resolves kAuto

struct DetectionOptions {
  Detector detector = Detector::kSectorBased;
  Refinement refinement = Refinement::kAuto;
  int threads = 0;  // 0: std::thread::hardware_concurrency()
  // Classic detector's cornerSubPix settings (OpenCV's calibration test).
  int subpix_half_window = 5;  // cv::cornerSubPix winSize (5,5): a (2*5+1)^2 window
  int subpix_iterations = 30;
  double subpix_eps = 0.1;
  // AprilTag: minimum tags for a usable view (4 corners each).
  int apriltag_min_tags = 2;
  void Check() const;
};

// The board seen in one image: `found` with point indices (BoardSpec numbering) and pixels.
struct ImageDetection {
  std::string path;
  int64_t t_ns = 0;
  int width = 0, height = 0;
  bool found = false;
  std::vector<int> ids;                  // board point indices
  std::vector<Eigen::Vector2d> corners;  // pixels, same order as ids
  double seconds = 0;                    // detection time
};

struct ImageInput {
  std::string path;
  int64_t t_ns = 0;
};

// Detects the board in every image (parallel). Throws InputError naming the file when an image
// cannot be read.
std::vector<ImageDetection> DetectBoards(const std::vector<ImageInput>& images,
                                         const BoardSpec& board, const DetectionOptions& options);

// Writes the corners cache (see the file comment). Detections of every camera go into one file.
// Grid points follow mrcal's order (BoardSpec::GridIndex); only regular-grid boards can be
// written for mrcal (others are written with their own point order and a comment saying so).
void WriteCornersVnl(const std::string& path, const BoardSpec& board,
                     const std::vector<ImageDetection>& detections, const std::string& comment);

}  // namespace stereocal::zhang
