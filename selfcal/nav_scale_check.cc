#include "selfcal/nav_scale_check.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "selfcal/acceptance.h"
#include "selfcal/estimator.h"

namespace stereocal::selfcal {

namespace {

constexpr double kMadToSigma = 1.4826;  // 1.4826 x MAD estimates a Gaussian's sigma
constexpr double kKeepSigmas = 4.0;

}  // namespace

NavScaleCheck::NavScaleCheck(SreData data, std::vector<int> frame, double nav_scale_sigma_pct)
    : data_(std::move(data)), frame_(std::move(frame)), nav_scale_sigma_pct_(nav_scale_sigma_pct) {}

std::string NavScaleCheck::Measures() const {
  return "baseline against the navigation's translation (not the focal length, which cancels): "
         "scale restraints of " +
         std::to_string(triplets()) + " triplets on stereo pairs held out of the solve (1-sigma " +
         "includes the navigation's own scale 1-sigma of " + Fixed(nav_scale_sigma_pct_, 2) + " %)";
}

CheckMeasurement NavScaleCheck::Measure(const StereoRig& rig) const {
  const std::vector<double> r = SreResiduals(data_, RigState::FromRig(rig));
  std::vector<double> finite;
  for (double x : r)
    if (std::isfinite(x)) finite.push_back(x);
  CheckMeasurement m;
  if (static_cast<int>(finite.size()) < kNavCheckMinTriplets) {
    m.baseline_scale.note = "only " + std::to_string(finite.size()) + " held-out triplets (need " +
                            std::to_string(kNavCheckMinTriplets) + ")";
    return m;
  }
  const double median = UpperMedian(finite);
  std::vector<double> dev;
  dev.reserve(finite.size());
  for (double x : finite) dev.push_back(std::abs(x - median));
  const double limit = kKeepSigmas * kMadToSigma * UpperMedian(dev);
  std::vector<double> kept;
  std::vector<int> cluster;
  for (size_t i = 0; i < r.size(); ++i)
    if (std::isfinite(r[i]) && std::abs(r[i] - median) <= limit) {
      kept.push_back(r[i]);
      cluster.push_back(frame_[i]);
    }
  std::vector<int> frames = cluster;
  std::sort(frames.begin(), frames.end());
  if (std::unique(frames.begin(), frames.end()) - frames.begin() < kNavCheckMinFrames) {
    m.baseline_scale.note =
        "held-out triplets in fewer than " + std::to_string(kNavCheckMinFrames) + " frames";
    return m;
  }
  double mean = 0, se = 0;
  ClusteredMean(kept, cluster, &mean, &se);
  m.baseline_scale.measured = true;
  m.baseline_scale.error = 100.0 * (std::exp(-mean) - 1.0);
  m.baseline_scale.sigma = std::hypot(100.0 * se, nav_scale_sigma_pct_);
  return m;
}

std::shared_ptr<NavScaleCheck> BuildNavScaleCheck(const std::vector<StereoEpoch>& epochs, int gap,
                                                  const StereoRig& rig,
                                                  const SelfCalibrationOptions& opt) {
  const bool both[kNumConstellations] = {true, true};
  SreData data;
  std::vector<int> frame;
  for (int h = gap; h < static_cast<int>(epochs.size()); ++h) {
    if (!IsHeldOut(h)) continue;
    // Two epochs, gap 1: the triplets of pair h with its partner only.
    const TripletBuild b =
        BuildTriplets({epochs[h - gap], epochs[h]}, rig, 1, both, opt.matching, opt.num_threads);
    for (const Triplet& t : b.data.triplets) {
      data.triplets.push_back(t);
      frame.push_back(h);
    }
  }
  if (opt.verbose)
    std::cerr << "selfcal: held-out navigation check: " << data.triplets.size() << " triplets\n";
  return std::make_shared<NavScaleCheck>(std::move(data), std::move(frame),
                                         opt.nav_scale_sigma_pct);
}

std::shared_ptr<NavScaleCheck> NavScaleCheckForSession(const Session& session,
                                                       const std::vector<StereoPairFiles>& pairs,
                                                       const StereoRig& rig,
                                                       const SelfCalibrationOptions& opt) {
  if (!session.HasNav() || !session.info().body_from_cam0) return nullptr;
  const NavTrack nav = session.LoadNav();
  std::vector<StereoPairFiles> covered;
  for (const StereoPairFiles& p : pairs)
    if (nav.Covers(p.t_ns)) covered.push_back(p);
  if (covered.size() < 2) return nullptr;
  const std::vector<StereoEpoch> epochs = NavEpochs(nav, *session.info().body_from_cam0, covered);
  return BuildNavScaleCheck(epochs, TemporalGap(opt, epochs), rig, opt);
}

}  // namespace stereocal::selfcal
