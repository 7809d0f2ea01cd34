// Zhang's closed-form camera calibration from views of a planar board:
//   Z. Zhang, "A flexible new technique for camera calibration", IEEE Transactions on Pattern
//   Analysis and Machine Intelligence 22(11):1330-1334, 2000.
//
// 1. A homography H (board plane z = 0 -> pixels) per view, by the normalised DLT (Hartley 1997:
//    points shifted to their centroid and scaled to mean distance sqrt(2) before the SVD).
// 2. B = K^-T K^-1 from the constraints h1^T B h2 = 0, h1^T B h1 = h2^T B h2 of every view
//    (Zhang sec. 3.1, V b = 0 with b = [B11 B12 B22 B13 B23 B33]), plus the zero-skew row
//    [0 1 0 0 0 0] (our lens models have no skew; it also allows 2 views). Pixel coordinates are
//    first mapped by a fixed similarity N (centre and scale by the image size) so the columns of
//    V have comparable magnitudes; K = N^-1 K' at the end.
// 3. K from B in closed form (Zhang appendix B), per-view extrinsics r1 = l K^-1 h1,
//    r2 = l K^-1 h2, r3 = r1 x r2, t = l K^-1 h3 with l = 1/|K^-1 h1|, R projected onto SO(3)
//    by SVD (Zhang appendix C).
// 4. Radial distortion k1 k2 by linear least squares (Zhang sec. 3.3, eq. 13):
//    [(u-u0) r^2  (u-u0) r^4; (v-v0) r^2  (v-v0) r^4] [k1 k2]^T = [u_obs - u; v_obs - v].
// The result seeds the mrcal / OpenCV refinement; it is not the final calibration.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/rigid3.h"

namespace stereocal::zhang {

struct PlanarView {
  std::vector<Eigen::Vector2d> board_xy;  // board-plane points (z = 0), metres
  std::vector<Eigen::Vector2d> pixels;    // their observed pixels
};

struct ZhangResult {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // fx 0 cx; 0 fy cy; 0 0 1 (skew forced 0)
  double k1 = 0, k2 = 0;
  std::vector<Rigid3> cam_from_board;  // one per view
  std::vector<Eigen::Matrix3d> homographies;
};

// Normalised DLT homography board_xy -> pixels (>= 4 points); nullopt when degenerate.
std::optional<Eigen::Matrix3d> FitHomography(const std::vector<Eigen::Vector2d>& from,
                                             const std::vector<Eigen::Vector2d>& to);

// Zhang's closed form. `width`, `height` give the normalisation. nullopt when the views do not
// constrain K (fewer than 2 views, parallel boards, B not positive definite).
std::optional<ZhangResult> ZhangClosedForm(const std::vector<PlanarView>& views, int width,
                                           int height, bool estimate_distortion = true);

}  // namespace stereocal::zhang
