// Image side of SRE self-calibration: features once per image (SIFT default, ORB, AKAZE; OpenCV),
// pairwise matching (ratio test + mutual check), geometric verification on every image pair of a
// triplet (fundamental matrix, USAC MAGSAC; the stereo pair also against the current calibration's
// epipolar geometry), triplets for SRE1 (R_k, L_k, L_k-gap) and SRE2 (L_k-gap, R_k-gap, R_k) and
// spatial bucketing with a per-cell cap. OpenCV stays inside the .cc.
#pragma once

#include <string>
#include <vector>

#include "core/camera_model.h"
#include "selfcal/acceptance.h"
#include "selfcal/option_names.h"
#include "selfcal/sre_solver.h"

namespace stereocal::selfcal {

// The feature detector (MatchingOptions::features).
enum class FeatureKind { kSift, kOrb, kAkaze };
const OptionNames<FeatureKind>& FeatureKindNames();  // sift, orb, akaze

struct MatchingOptions {
  FeatureKind features = FeatureKind::kSift;
  int max_features = 3000;  // per image (sift, orb)
  // Features are detected on the image resized by this factor (area averaging) and their
  // positions mapped back to full-resolution pixels: SIFT's cost scales with the pixel count (its
  // first octave doubles the image), so 0.75 halves it (docs/selfcal.md "Speed"). 1: full size.
  // The methods' defaults (kSreDetectScale, kEpipolarDetectScale) are chosen by the command line.
  double detect_scale = 1.0;
  // Every match is refined at full resolution by Lucas-Kanade (OpenCV, one pyramid level): the
  // common image's keypoint stays, the other images' points move to where its patch is
  // (docs/selfcal.md "Sub-pixel refinement"). Detector keypoints are only as exact as their scale,
  // and the less so the smaller the detection image. 0 turns it off; else the window side (px).
  int refine_window_px = 15;
  double ratio = 0.8;  // Lowe's ratio test
  bool ransac = true;  // fundamental-matrix RANSAC on every pair
  double ransac_threshold_px = 1.0;
  double epipolar_threshold_px = 2.0;  // stereo matches vs the current calibration (undistorted px)
  int bucket_px = 64;                  // cell size of the spatial bucketing (common image)
  int per_cell = 1;                    // triplets kept per cell and constellation and epoch
  void Check() const;                  // throws InputError
};

// The methods' default detection scales (campaign of docs/selfcal.md "Sub-pixel refinement"):
// SRE's solve is limited by the navigation, not by the keypoints, and 0.75 keeps a full session
// inside the time budget; the epipolar method's yaw rests on the keypoints' sub-pixel geometry
// alone and is fast anyway.
constexpr double kSreDetectScale = 0.75;
constexpr double kEpipolarDetectScale = 1.0;

// One stereo epoch: the two images and where the left camera was.
struct StereoEpoch {
  std::string left_path, right_path;
  EpochPose pose;
};

struct StageCounts {
  long matched = 0;   // joined from ratio-tested, mutually checked pair matches
  long verified = 0;  // after RANSAC on every pair (= matched with --no-ransac)
  long bucketed = 0;  // after the per-cell cap and the sub-pixel refinement
};

struct TripletBuild {
  SreData data;
  StageCounts counts[kNumConstellations];
  long features_total = 0;
  double features_seconds = 0, matching_seconds = 0;
};

// Stereo matches of frames held back from the solve, for the acceptance test (acceptance.h):
// the same features, ratio test, mutual check and fundamental-matrix RANSAC as the solve's
// stereo pairs, but no gate against the initial calibration's epipolar geometry (the test
// compares that calibration with the new one, so the matches must not be chosen by either).
// frame[i] is epochs[i]'s stereo pair index (the test's cluster).
std::vector<HeldOutMatch> MatchHeldOut(const std::vector<StereoEpoch>& epochs,
                                       const std::vector<int>& frame, const StereoRig& rig,
                                       const MatchingOptions& options, int num_threads,
                                       double* seconds = nullptr);

// The builders below take `options` as MatchingOptions::Check accepted them (the entry point
// checks once). Constellations: which of SRE1/SRE2 to build. Throws InputError for unreadable
// images or images whose size differs from the rig's.
TripletBuild BuildTriplets(const std::vector<StereoEpoch>& epochs, const StereoRig& rig, int gap,
                           const bool (&constellations)[kNumConstellations],
                           const MatchingOptions& options, int num_threads);

// Stereo matches only (the epipolar self-calibration): the same features, ratio test, mutual
// check, epipolar check against the rig and fundamental-matrix RANSAC as the triplets' stereo
// pairs, for every epoch (StereoMatch::epoch = index into `epochs`; poses are not used).
struct StereoMatchBuild {
  std::vector<StereoMatch> matches;  // by epoch, then left keypoint index
  long features_total = 0;
  double features_seconds = 0, matching_seconds = 0;
};
StereoMatchBuild BuildStereoMatches(const std::vector<StereoEpoch>& epochs, const StereoRig& rig,
                                    const MatchingOptions& options, int num_threads);

}  // namespace stereocal::selfcal
