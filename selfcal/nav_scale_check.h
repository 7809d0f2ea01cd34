// Independent check (1): held-out scale restraints against the navigation. On stereo pairs held
// back from the solve (every 5th), SRE triplets with each pair's temporal partner; each triplet's
// scale restraint r = log(lambda_stereo / lambda_nav) (sre_cost.h) compares the range the
// calibration triangulates across the baseline with the range the navigation's translation
// triangulates, so exp(-mean r) - 1 is the calibration's baseline error against the
// navigation (quantity baseline_scale, independent_check.h: the focal length cancels to first
// order, so this is no check of f; on the synthetic sideways voyage of the unit test both focal
// lengths 2 % long move it by +2.4 %, through the rotations, not -2 % as the depth). The mean is
// over the triplets within 4 robust sigmas of the median, its 1-sigma the frame-clustered standard
// error (acceptance.h ClusteredMean) added in quadrature to the navigation's own scale 1-sigma
// (SelfCalibrationOptions::nav_scale_sigma_pct): a biased navigation makes this check biased too,
// which only LiDAR or target GNSS can see. Available whenever the session has navigation and a
// camera mounting, for both methods (the epipolar method does not use the navigation in its solve,
// its acceptance may).
#pragma once

#include <memory>
#include <vector>

#include "selfcal/independent_check.h"
#include "selfcal/self_calibrator.h"

namespace stereocal::selfcal {

class NavScaleCheck : public IndependentCheck {
 public:
  // `frame[i]`: the held-out pair index of data.triplets[i] (the standard error's cluster).
  NavScaleCheck(SreData data, std::vector<int> frame, double nav_scale_sigma_pct);
  std::string Name() const override { return "held_out_nav_scale"; }
  std::string Measures() const override;
  CheckMeasurement Measure(const StereoRig& rig) const override;
  int triplets() const { return static_cast<int>(data_.triplets.size()); }

 private:
  SreData data_;
  std::vector<int> frame_;
  double nav_scale_sigma_pct_;
};

constexpr int kNavCheckMinTriplets = 30;
constexpr int kNavCheckMinFrames = 3;

// Triplets of every held-out pair h (IsHeldOut) of `epochs` (all pairs, in order, NavEpochs) with
// its partner h - gap, matched under `rig` as the solve's triplets are.
std::shared_ptr<NavScaleCheck> BuildNavScaleCheck(const std::vector<StereoEpoch>& epochs, int gap,
                                                  const StereoRig& rig,
                                                  const SelfCalibrationOptions& options);

// For a session with nav0 and body_from_cam0 (else nullptr): the pairs the navigation covers, the
// gap of options (TemporalGap) and BuildNavScaleCheck. For the epipolar method.
std::shared_ptr<NavScaleCheck> NavScaleCheckForSession(const Session& session,
                                                       const std::vector<StereoPairFiles>& pairs,
                                                       const StereoRig& rig,
                                                       const SelfCalibrationOptions& options);

}  // namespace stereocal::selfcal
