// Independent checks of a self-calibration's depth scale and yaw that need eval's stereo depth
// (selfcal/independent_check.h): apps/ makes them and injects them into the selfcal run through
// SelfCalibrationOptions::independent_checks, because selfcal and eval are sibling modules that
// do not include each other (docs/architecture.md). The fit itself stays in its one home,
// eval/depth_lidar.h; moving SGBM and the LiDAR mapping into core would give core OpenCV's
// stereo matcher for one caller.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/session.h"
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

// The checks a session supports beyond its navigation: LiDAR when it has lidar0/ and
// options.max_frames > 0.
selfcal::IndependentChecks SessionDepthChecks(const Session& session,
                                              const LidarCheckOptions& options = {});

}  // namespace stereocal::apps
