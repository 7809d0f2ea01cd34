// Synthetic board views for the zhang tests: a known camera (or rig) looking at a board in
// varied poses; corners by projection through core's CameraModel (noise optional).
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "zhang/board.h"
#include "zhang/detection.h"

namespace stereocal::test {

// Board poses cam_from_board: the board centred ahead at 0.45-0.75 m (for a 9x6 board of 3 cm),
// tilted up to ~35 degrees about varied axes, offset so the corners of the image are covered.
inline std::vector<Rigid3> BoardPoses(int n, double scale, const zhang::BoardSpec& board,
                                      unsigned seed = 1, double x_centre = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double w = (board.cols - 1) * board.square_m, h = (board.rows - 1) * board.square_m;
  std::vector<Rigid3> poses;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis(u(rng), u(rng), 0.3 * u(rng));
    const double angle = (0.25 + 0.35 * std::abs(u(rng)));
    const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis.normalized()));
    const double z = scale * (0.6 + 0.15 * u(rng));
    const Eigen::Vector3d centre(x_centre + 0.1 * scale * u(rng), 0.08 * scale * u(rng), z);
    // cam_from_board: the board centre maps to `centre`.
    const Eigen::Vector3d board_centre(w / 2, h / 2, 0);
    poses.emplace_back(q, centre - q * board_centre);
  }
  return poses;
}

// Detections of `board` under cam_from_board poses; views with a corner outside the image or
// behind the camera are dropped. Gaussian pixel noise `sigma_px`.
inline std::vector<zhang::ImageDetection> SyntheticDetections(
    const CameraModel& camera, const std::vector<Rigid3>& cam_from_board,
    const zhang::BoardSpec& board, double sigma_px, unsigned seed, const std::string& tag,
    std::vector<int>* kept = nullptr) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_px);
  std::vector<zhang::ImageDetection> out;
  const auto X = board.ObjectPoints();
  for (size_t v = 0; v < cam_from_board.size(); ++v) {
    zhang::ImageDetection d;
    d.path = tag + std::to_string(v) + ".png";
    d.t_ns = static_cast<int64_t>(v + 1) * 1000;
    d.width = camera.width;
    d.height = camera.height;
    d.found = true;
    for (size_t k = 0; k < X.size(); ++k) {
      Eigen::Vector2d q;
      if (!camera.Project(cam_from_board[v] * X[k], &q) || q.x() < 0 || q.y() < 0 ||
          q.x() > camera.width - 1 || q.y() > camera.height - 1) {
        d.found = false;
        break;
      }
      if (sigma_px > 0) q += Eigen::Vector2d(noise(rng), noise(rng));
      d.ids.push_back(static_cast<int>(k));
      d.corners.push_back(q);
    }
    if (!d.found) {
      d.ids.clear();
      d.corners.clear();
    } else if (kept) {
      kept->push_back(static_cast<int>(v));
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace stereocal::test
