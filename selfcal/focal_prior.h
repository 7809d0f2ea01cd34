// The focal lengths as the data see them. Coplanarity (vertical disparity) sees the right/left
// focal ratio; nothing but the navigation's metric motion sees the common scale of all four focal
// lengths; a pixel's aspect (fy / fx) is a property of the sensor that neither temperature nor a
// remount changes. The prior on the four focal lengths is therefore put on these coordinates
// (logarithms, relative to the prior mean):
//   focal.scale  = mean(log fx_l, log fy_l)  (the common scale, carried by the left camera)
//   focal.ratio  = mean(log fx_r, log fy_r) - mean(log fx_l, log fy_l)
//   left.aspect  = log fy_l - log fx_l,   right.aspect = log fy_r - log fx_r
// Moving focal.scale alone scales all four focal lengths together (the ratio is kept), so it is
// the direction only the navigation sees. It is measured on the left camera, not as the mean of
// all four, because of what holding it means: when the data cannot support the common scale it
// is held at the prior, and a held mean of the four would split a real right/left ratio change
// between the cameras (a right camera 0.3 % longer became left -0.15 %, right +0.15 % on
// s1-apriltags, traffic-overtaken and s2-facade seed 2: the unchanged left camera made worse by
// 0.7 px). Held on the left, the ratio change goes to the right camera, as in the epipolar
// method, whose focal ratio is also right over left with the left held.
// and each can be held at the prior (its sigma shrunk to kHeldFraction of itself) when the data
// cannot support it (SreSolveOptions::hold_unsupported).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace ceres {
class CostFunction;
}

namespace stereocal::selfcal {

struct RigState;

constexpr int kNumFocalCoords = 4;
extern const char* const kFocalCoordNames[kNumFocalCoords];
// Rows: the coordinates as linear combinations of (log fx_l, log fy_l, log fx_r, log fy_r).
Eigen::Matrix4d FocalCoordMatrix();

struct FocalPrior {
  bool enabled = false;  // the four focal lengths are free and the prior is structured
  std::array<double, 4> mean_log = {0, 0, 0, 0};  // log fx_l, fy_l, fx_r, fy_r of the prior mean
  std::array<double, 4> sigma = {0, 0, 0, 0};     // per coordinate (relative, log units)
  std::array<bool, 4> held = {false, false, false, false};
};
constexpr double kHeldFraction = 1e-4;

// Prior sigmas of the coordinates: the documented drift (docs/selfcal.md: a common temperature
// drift of 0.5 %, each camera's own 0.3 %, pixel aspect 0.01 %) in quadrature with the
// reference's relative focal sigmas (fx_l, fy_l, fx_r, fy_r, taken as independent).
FocalPrior MakeFocalPrior(const RigState& mean, const std::array<double, 4>& reference_rel_sigma);

// Quadratic prior on the coordinates over the two intrinsics blocks (first four entries fx fy cx
// cy of each; block size n).
ceres::CostFunction* MakeFocalPriorCost(const FocalPrior& p, int n);

// Gradient of coordinate h with respect to (fx_l, fy_l, fx_r, fy_r) at a state, and the direction
// in those parameters that changes coordinate h alone by one unit.
Eigen::Vector4d FocalCoordGradient(const RigState& s, int h);
Eigen::Vector4d FocalCoordDirection(const RigState& s, int h);
// Coordinate values of a state relative to another (log units).
Eigen::Vector4d FocalCoords(const RigState& s, const RigState& relative_to);

}  // namespace stereocal::selfcal
