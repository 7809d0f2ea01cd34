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

// A known stereo rig (OpenCV5 lenses, 640x480, 6 cm baseline) and its view of a 9x6 board of
// 3 cm squares from n poses, with Gaussian corner noise `sigma` px.
struct SyntheticRig {
  zhang::BoardSpec board = zhang::BoardSpec::Parse("chessboard:9x6:0.03");
  CameraModel left{LensModel::kOpenCV5,
                   {802.0, 799.0, 322.5, 238.0, -0.21, 0.05, 0.0008, -0.0005, 0.01},
                   640,
                   480};
  CameraModel right{LensModel::kOpenCV5,
                    {805.0, 803.0, 317.0, 243.5, -0.19, 0.04, -0.0004, 0.0006, 0.0},
                    640,
                    480};
  Rigid3 right_from_left{
      Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.1, 1, 0.05).normalized())),
      Eigen::Vector3d(-0.06, 0.002, 0.001)};

  std::vector<std::vector<zhang::ImageDetection>> Detections(int n, double sigma,
                                                             bool stereo) const {
    const auto left_from_board = BoardPoses(n, 0.75, board, 5, 0.03);
    std::vector<Rigid3> right_from_board;
    for (const auto& p : left_from_board) right_from_board.push_back(right_from_left * p);
    std::vector<std::vector<zhang::ImageDetection>> out;
    out.push_back(SyntheticDetections(left, left_from_board, board, sigma, 1, "left"));
    if (stereo)
      out.push_back(SyntheticDetections(right, right_from_board, board, sigma, 2, "right"));
    return out;
  }
};

}  // namespace stereocal::test
