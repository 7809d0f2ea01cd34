// Calibration boards: what the detector looks for and where its points lie on the board.
//
//   chessboard:COLSxROWS:SQUARE_M           COLS x ROWS inner corners, squares of SQUARE_M metres.
//                                           Point (i, j) (row i, column j) at (j s, i s, 0);
//                                           index i*COLS + j (OpenCV's and mrcal's order).
//   apriltag-grid:COLSxROWS:SIZE_M:SPACING  COLS x ROWS tags (libapriltag family, default
//                                           tag36h11, ids 0.. row-major from the board origin),
//                                           tag edge SIZE_M, gap SPACING * SIZE_M (Kalibr's
//                                           convention). Point 4*id + k is corner k of tag id in
//                                           libapriltag's order (see ObjectPoints()).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/session.h"

namespace stereocal::zhang {

struct BoardSpec {
  enum class Type { kChessboard, kAprilTagGrid };
  Type type = Type::kChessboard;
  int cols = 0, rows = 0;  // inner corners (chessboard) or tags (apriltag-grid)
  double square_m = 0;     // chessboard square or tag edge
  double tag_spacing = 0;  // apriltag-grid: gap / tag edge
  std::string family = "tag36h11";

  // Parses the --board syntax above; throws InputError naming the text and what is wrong.
  static BoardSpec Parse(const std::string& text);
  // From session.yaml's `target`.
  static BoardSpec FromTarget(const BoardTarget& target);
  // Throws InputError when inconsistent (sizes, family).
  void Check() const;
  std::string ToString() const;

  int NumPoints() const { return type == Type::kChessboard ? cols * rows : 4 * cols * rows; }
  // Board-frame points (z = 0), indexed as described above.
  std::vector<Eigen::Vector3d> ObjectPoints() const;

  // mrcal models a board as a regular width_n x height_n grid of points with one spacing. A
  // chessboard is one; an AprilTag grid is one only when the gap equals the tag edge
  // (tag_spacing == 1), then its corners form a (2 COLS) x (2 ROWS) grid.
  bool IsRegularGrid() const;
  int GridWidth() const;   // points per grid row (mrcal object_width_n)
  int GridHeight() const;  // mrcal object_height_n
  double GridSpacing() const;
  // Grid index (row-major, GridWidth() per row) of point `index`.
  int GridIndex(int index) const;
};

}  // namespace stereocal::zhang
