// Internal to zhang/: the valid-intrinsics region of a camera of a solved board problem, as
// mrcal-calibrate-cameras computes it (valid_intrinsics_region.cc).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "zhang/problem.h"

namespace stereocal::zhang {

// mrcal-calibrate-cameras's --valid-intrinsics-region-parameters, with its defaults (the
// uncertainty is taken at infinity, the fifth parameter's default 0).
struct ValidIntrinsicsRegionParameters {
  double uncertainty_factor = 1.0;  // valid: worst-direction 1-sigma < this * residual sigma
  double max_mean_px = 0.5;         // and the cell's mean residual < this
  double stdev_factor = 1.5;        // and the cell's residual stdev < this * residual sigma
  int min_count = 3;                // and the cell has more than this many residual coordinates
};

// A closed contour in imager pixels (integer-valued, first point repeated at the end); empty
// when no part of the imager is valid.
std::vector<Eigen::Vector2d> ValidIntrinsicsRegion(
    const Problem& problem, const Solution& sol, int camera,
    const ValidIntrinsicsRegionParameters& parameters = {});

}  // namespace stereocal::zhang
