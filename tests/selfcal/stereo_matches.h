// Synthetic stereo matches of a rig for the acceptance and epipolar tests: a random left pixel, a
// range of 20-100 m, projected into the right camera with core's CameraModel::Project (independent
// of the code under test); Gaussian noise on both pixels; optionally a fraction of outliers (the
// right pixel replaced by a uniform random one, from a second generator so the inliers stay the
// same).
#pragma once

#include <Eigen/Core>
#include <random>
#include <vector>

#include "core/camera_model.h"
#include "selfcal/acceptance.h"

namespace stereocal::selfcal::test {

inline std::vector<HeldOutMatch> MakeMatches(const StereoRig& rig, int frames, int per_frame,
                                             double noise_px, unsigned seed,
                                             double outlier_fraction = 0.0) {
  std::mt19937 rng(seed), outlier_rng(seed + 7919u);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> gauss(0, noise_px > 0 ? noise_px : 1.0);
  const double scale = noise_px > 0 ? 1.0 : 0.0;
  std::vector<HeldOutMatch> out;
  for (int f = 0; f < frames; ++f) {
    for (int made = 0; made < per_frame;) {
      const Eigen::Vector2d ql(20 + uni(rng) * (rig.left.width - 40),
                               20 + uni(rng) * (rig.left.height - 40));
      Eigen::Vector3d ray;
      if (!rig.left.Unproject(ql, &ray)) continue;
      Eigen::Vector2d qr;
      if (!rig.right.Project(rig.right_from_left * (ray.normalized() * (20 + 80 * uni(rng))), &qr))
        continue;
      if (qr.x() < 5 || qr.y() < 5 || qr.x() > rig.right.width - 6 || qr.y() > rig.right.height - 6)
        continue;
      HeldOutMatch m;
      m.frame = f;
      m.left = ql + scale * Eigen::Vector2d(gauss(rng), gauss(rng));
      m.right = qr + scale * Eigen::Vector2d(gauss(rng), gauss(rng));
      if (uni(outlier_rng) < outlier_fraction)
        m.right = Eigen::Vector2d(uni(outlier_rng) * (rig.right.width - 1),
                                  uni(outlier_rng) * (rig.right.height - 1));
      out.push_back(m);
      ++made;
    }
  }
  return out;
}

}  // namespace stereocal::selfcal::test
