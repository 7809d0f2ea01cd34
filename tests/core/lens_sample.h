// Random cameras of every registered lens model (core/lens_models.h), shared by the core tests.
#pragma once

#include <random>
#include <vector>

#include "core/camera_model.h"
#include "core/lens_models.h"

namespace stereocal::test {

// The registered models in list order.
inline std::vector<LensModel> RegisteredModels() {
  std::vector<LensModel> out;
  ForEachLensModel([&](auto m) { out.push_back(decltype(m)::kModel); });
  return out;
}

// Random intrinsics in the valid domain around the model's typical lens (kTypical): focal lengths
// +-50 px, principal point within 20 px of the image centre, each distortion term +-10 % plus a
// small absolute spread. Every value uses all 17 digits, so a writer that loses digits fails.
inline CameraModel RandomCamera(LensModel lens, std::mt19937& rng, int width = 1224,
                                int height = 1024) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> p = VisitLensModel(lens, [](auto m) {
    const auto& t = decltype(m)::kTypical;
    return std::vector<double>(t.begin(), t.end());
  });
  p[0] += 50 * u(rng);
  p[1] += 50 * u(rng);
  p[2] = width / 2.0 + 20 * u(rng);
  p[3] = height / 2.0 + 20 * u(rng);
  for (size_t i = 4; i < p.size(); ++i) p[i] += 0.1 * p[i] * u(rng) + 0.0005 * u(rng);
  return CameraModel(lens, p, width, height);
}

}  // namespace stereocal::test
