// Independent checks of the do-no-harm test (docs/selfcal.md "Independent checks"): what matters
// for depth - the common scale f * B and the relative yaw - measured by something the solve did
// not optimise, for the initial and for the new calibration. The held-out coplanarity test
// (acceptance.h) cannot see either: a common focal scale and a yaw barely move the vertical
// disparity.
//
// A check measures, for one calibration, its error in some of three quantities with a 1-sigma:
//   depth_scale:    100 (Z_check / Z_stereo - 1) %  (> 0: the calibration's depth is too short)
//   yaw:            the calibration's relative yaw minus the check's, deg
//   baseline_scale: 100 (B_check / B - 1) %: the navigation's translation against the baseline.
//                   The focal length cancels from it to first order (a stereo range and a
//                   range triangulated over the ship's motion both scale with f), so it is not a
//                   check of the depth scale f * B: a quantity of its own, never "decisive" for
//                   depth, but it vetoes a baseline the navigation contradicts.
// JudgeCheck compares the new calibration's error with the initial one's, with sigma = the two
// 1-sigmas in quadrature and "further" = |new| - |initial|:
//   contradicts    further > significant_sigmas x sigma (significantly further), or |new| beyond
//                  the tolerance, further by more than 1 sigma, and the new 1-sigma within the
//                  tolerance (the check can tell)
//   cannot decide  otherwise, when either 1-sigma is wider than the tolerance: it neither vetoes
//                  nor vouches
//   agrees         otherwise
// The tolerances are the do-no-harm targets on real data: f * B within 0.5 % of the check's, yaw
// within 0.01 deg, or no further than the initial calibration's.
//
// selfcal does not depend on eval: checks that need SGBM disparity or target tracks (LiDAR, target
// GNSS) are implemented in apps/ on top of eval and injected through
// SelfCalibrationOptions::independent_checks; the held-out scale restraints against the
// navigation live here (nav_scale_check.h).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/camera_model.h"

namespace stereocal::selfcal {

// One calibration's error in one quantity as a check sees it.
struct CheckedError {
  bool measured = false;  // false: the check could not measure it (note says why)
  std::string note;
  double error = 0, sigma = 0;  // units above; sigma > 0
};

// The quantities of one calibration; a check measures some of them (the others stay
// measured = false with an empty note: no row).
struct CheckMeasurement {
  CheckedError depth_scale, yaw, baseline_scale;
};

class IndependentCheck {
 public:
  virtual ~IndependentCheck() = default;
  virtual std::string Name() const = 0;      // "lidar_depth", "held_out_nav_scale", ...
  virtual std::string Measures() const = 0;  // one sentence: against what, on which data
  // Throws only for bad input (InputError); data too thin to measure is `measured = false`.
  virtual CheckMeasurement Measure(const StereoRig& rig) const = 0;
};

using IndependentChecks = std::vector<std::shared_ptr<const IndependentCheck>>;

struct CheckTolerances {
  double depth_scale_pct = 0.5;
  double yaw_deg = 0.01;
  double significant_sigmas = 3.0;
  void Check() const;  // InputError
};

constexpr const char* kAgrees = "agrees";
constexpr const char* kContradicts = "contradicts";
constexpr const char* kCannotDecide = "cannot decide";
constexpr const char* kNotMeasured = "not measured";

// One row of the acceptance's check list: one quantity of one check.
struct CheckResult {
  std::string name, measures;
  std::string quantity;  // "depth_scale" | "yaw" | "baseline_scale"
  std::string unit;      // "%" | "deg"
  CheckedError initial, updated;
  double tolerance = 0;
  std::string verdict;  // kAgrees, kContradicts, kCannotDecide, kNotMeasured
  std::string reason;
  bool Decisive() const { return verdict == kAgrees || verdict == kContradicts; }
  bool Contradicts() const { return verdict == kContradicts; }
  nlohmann::json ToJson() const;
};

CheckResult JudgeCheck(const std::string& name, const std::string& measures,
                       const std::string& quantity, const CheckedError& initial,
                       const CheckedError& updated, const CheckTolerances& tolerances = {});

// Every check on both calibrations, one row per quantity a check measured on either.
std::vector<CheckResult> RunIndependentChecks(const IndependentChecks& checks,
                                              const StereoRig& initial, const StereoRig& updated,
                                              const CheckTolerances& tolerances = {});

}  // namespace stereocal::selfcal
