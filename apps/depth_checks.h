// Independent checks of a self-calibration's depth scale and yaw that need eval's stereo depth
// (selfcal/independent_check.h): apps/ makes them and injects them into the selfcal run through
// SelfCalibrationOptions::independent_checks, because selfcal and eval are sibling modules that
// do not include each other (docs/architecture.md). The fit itself stays in its one home,
// eval/depth_lidar.h; moving SGBM and the LiDAR mapping into core would give core OpenCV's
// stereo matcher for one caller.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/session.h"
#include "eval/depth_gnss.h"
#include "eval/depth_lidar.h"
#include "eval/disparity.h"
#include "selfcal/independent_check.h"

namespace stereocal::apps {

struct LidarCheckOptions {
  int max_frames = 20;  // evenly spaced over the pairs with a LiDAR scan (SGBM time)
  // num_disparities 0: twice the disparity at lidar.fit_min_m, 64-256 (the fit's points only).
  eval::SgbmOptions sgbm = [] {
    eval::SgbmOptions o;
    o.num_disparities = 0;
    return o;
  }();
  eval::LidarDepthOptions lidar;
};

// Check (2): stereo depth of SGBM on the rectified pair at the LiDAR points against the LiDAR
// depth, Z_lidar / Z_stereo = s (1 + delta g / d) fitted as `stereocal eval` does
// (eval::FitLidarRatio): depth scale 100 (s - 1) %, yaw -delta / f. The solve never sees the
// LiDAR, so every frame is independent of it.
class LidarDepthCheck : public selfcal::IndependentCheck {
 public:
  // Reads the images and depth maps of up to options.max_frames pairs with a scan (InputError
  // naming the file for unreadable or wrongly sized ones).
  LidarDepthCheck(const Session& session, const std::vector<StereoPairFiles>& pairs,
                  const LidarCheckOptions& options);
  std::string Name() const override { return "lidar_depth"; }
  std::string Measures() const override;
  selfcal::CheckMeasurement Measure(const StereoRig& rig) const override;
  int frames() const { return static_cast<int>(frames_.size()); }

 private:
  struct Frame {
    cv::Mat left, right, depth_m;
  };
  std::vector<Frame> frames_;
  LidarCheckOptions options_;
};

struct TargetCheckOptions {
  TargetCheckOptions();    // the defaults below
  int max_frames = 20;     // evenly spaced over the pairs the target tracks cover (SGBM time)
  eval::SgbmOptions sgbm;  // as `stereocal eval`: 256 disparities, near hulls included
  eval::DepthVsGnssOptions depth;
  // The ratio fit of the LiDAR check (eval::FitLidarRatio), one row per frame and boat (weight:
  // the stereo noise of its hull depth), 10-300 m, with a prior f * B within 1 % widened by the
  // GNSS 1-sigma over the range (boats are often seen over a narrow band of ranges, where s and
  // the yaw are nearly one parameter). bin_edges_m is not used.
  eval::LidarDepthOptions fit;
};

// Check (3): the target boats' GNSS. Per frame, the median stereo depth of the hull (SGBM of the
// pair rectified with the calibration) against the hull depth the target's and the own ship's
// GNSS give (eval::MeasureTargetDepth, as `stereocal eval` does), and the same fit as the LiDAR
// check over the frames' ratios. The hull silhouette is registered once, with the initial
// calibration, and measured there for every calibration: eval's registration looks for stereo
// depth near the GNSS depth, which a calibration far off in depth (0.1 deg of yaw is 14 % at
// 180 m on a 1.8 m rig) does not have, so it would measure the sea. The solve never sees the
// target GNSS; SRE uses the own ship's motion between frames, not its position against the boat.
class TargetGnssCheck : public selfcal::IndependentCheck {
 public:
  // InputError naming the file for unreadable or wrongly sized images.
  TargetGnssCheck(const Session& session, eval::TargetDepthInputs inputs, const StereoRig& initial,
                  const TargetCheckOptions& options);
  std::string Name() const override { return "target_gnss"; }
  std::string Measures() const override;
  selfcal::CheckMeasurement Measure(const StereoRig& rig) const override;
  int frames() const { return static_cast<int>(frames_.size()); }

 private:
  struct Frame {
    int64_t t_ns = 0;
    cv::Mat left, right;
    std::vector<std::optional<cv::Point>> registration;  // per target; none: not measured
  };
  cv::Mat Disparity(const eval::RectificationMaps& maps, const Frame& f) const;
  eval::DepthFrame MeasureFrame(const Rectification& rect, const cv::Mat& disparity, const Frame& f,
                                size_t target) const;
  std::vector<Frame> frames_;
  eval::TargetDepthInputs inputs_;
  Rigid3 body_from_cam0_;
  TargetCheckOptions options_;
};

// The checks a session supports beyond its navigation: LiDAR when it has lidar0/ and
// lidar.max_frames > 0; the target GNSS when it has own-ship nav, a target track with its
// session.yaml entry and body_from_cam0, target.max_frames > 0 and `initial` (the calibration
// the silhouettes are registered with) is given.
selfcal::IndependentChecks SessionDepthChecks(const Session& session,
                                              const LidarCheckOptions& lidar = {},
                                              const TargetCheckOptions& target = {},
                                              const std::optional<StereoRig>& initial = {});

}  // namespace stereocal::apps
