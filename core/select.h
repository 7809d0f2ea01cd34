// Even spacing over a sequence: the frames a bounded run uses (eval's disparity frames, the
// epipolar self-calibration's stereo pairs), the same everywhere so that two commands given the
// same N use the same frames.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

namespace stereocal {

// `n` items evenly spaced over `items` (first and last included; one: the middle); all of them
// when n is 0 or not smaller than the number of items.
template <typename T>
std::vector<T> SelectEvenly(const std::vector<T>& items, int n) {
  if (n <= 0 || n >= static_cast<int>(items.size())) return items;
  std::vector<T> selected;
  selected.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const size_t k = n == 1 ? items.size() / 2
                            : static_cast<size_t>(std::lround(static_cast<double>(i) *
                                                              (items.size() - 1) / (n - 1)));
    selected.push_back(items[k]);
  }
  return selected;
}

}  // namespace stereocal
