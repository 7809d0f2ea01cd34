#include "zhang/problem.h"

namespace stereocal::zhang {

Eigen::Vector2d BoardWarpBasis(const Problem& problem, int id) {
  if (!problem.board.IsRegularGrid()) return Eigen::Vector2d::Zero();
  const int g = problem.board.GridIndex(id);
  const int w = problem.board.GridWidth(), h = problem.board.GridHeight();
  const double u = 2.0 * (g % w) / (w - 1) - 1.0;
  const int row = g / w;
  const double v = 2.0 * row / (h - 1) - 1.0;
  return {1 - u * u, 1 - v * v};
}

Eigen::Vector3d WarpedBoardPoint(const Problem& problem, int id, const double* warp) {
  Eigen::Vector3d p = problem.object_points[id];
  if (warp && (warp[0] != 0 || warp[1] != 0))
    p.z() += BoardWarpBasis(problem, id).dot(Eigen::Vector2d(warp[0], warp[1]));
  return p;
}

bool ProjectObservation(const Problem& problem, const Solution& sol, const Observation& obs, int id,
                        Eigen::Vector2d* q) {
  const Eigen::Vector3d p_ref =
      sol.ref_from_board[obs.frame] * WarpedBoardPoint(problem, id, sol.board_warp);
  const Eigen::Vector3d p_cam = obs.camera == 0 ? p_ref : sol.right_from_left * p_ref;
  return sol.camera[obs.camera].Project(p_cam, q);
}

}  // namespace stereocal::zhang
