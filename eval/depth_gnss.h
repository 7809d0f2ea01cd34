// Depth of the target boat from stereo against its GNSS track (docs/evaluation-notes.md,
// docs/evaluation-notes.md). The stereo sees the hull; the GNSS antenna sits on top of it at a
// known offset: the antenna position, the boat's heading (course over ground) and the hull box
// from session.yaml give the hull surface, which is ray-cast per pixel in the rectified left view;
// the silhouette is registered to the disparity blob within the GNSS uncertainty; the comparison
// is per pixel, stereo depth minus hull depth, along the rectified z axis.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/navigation.h"
#include "core/rectify.h"
#include "core/rigid3.h"
#include "core/session.h"

namespace stereocal::eval {

struct DepthVsGnssOptions {
  double sigma_d_px = 0.25;      // disparity noise for the theoretical band
  double blob_tolerance = 0.25;  // keep pixels within +-25 % of the median stereo depth (blob)
  int min_pixels = 20;
  int erode_px = 2;                // hull silhouette eroded against disparity bleeding at edges
  double min_speed_mps = 0.3;      // below this the course over ground gives no heading
  double registration_sigmas = 3;  // silhouette search range: +- this many GNSS sigmas
  // The registration counts the silhouette's pixels whose stereo depth lies within
  // max(3 bands, this fraction of the hull depth) of the hull's: eval rates near-right
  // calibrations; the self-calibration's target check registers with the initial calibration,
  // which may be some percent off at a far boat (apps/depth_checks.h).
  double registration_gate = 0.05;
  std::vector<double> bin_edges_m = {0, 25, 50, 100, 200};
  void Check() const;
};

struct DepthFrame {
  int64_t t_ns = 0;
  bool in_view = false;
  std::string reason;  // why not measured, when not
  int pixels = 0;      // pixels compared
  // Of the silhouette's pixels, the fraction whose stereo depth lay within the registration's
  // gate at the shift it chose (0: nothing near the GNSS depth anywhere in the search: the shift
  // is a default, not a registration); 1 with a registration given from outside.
  double registered_fraction = 0;
  double range_m = 0;         // median hull depth (GNSS + hull model), rectified z
  double stereo_range_m = 0;  // median stereo depth over the same pixels
  double error_m = 0;         // median per-pixel (stereo - hull)
  double sigma_z_m = 0;       // Z^2 / (f B) * sigma_d
  double sigma_gnss_m = 0;    // target + own-ship horizontal GNSS 1-sigma, combined
  bool heading_from_course = true;
  cv::Rect box;                  // image region (rectified left), after registration
  int shift_u = 0, shift_v = 0;  // registration shift of the silhouette (px)
};

struct DepthBin {
  double range_min_m = 0, range_max_m = 0;
  int count = 0;
  double bias_m = 0, median_abs_error_m = 0, p95_abs_error_m = 0;
  double median_range_m = 0, sigma_z_m = 0, sigma_gnss_m = 0;  // band at the bin's median range
  bool within_2sigma = true, unbiased_1sigma = true;
};

// Context fixed for a session: own-ship track, target track and spec, mounting.
struct DepthContext {
  const NavTrack* nav = nullptr;
  const TargetTrack* target = nullptr;
  TargetBoatSpec spec;
  Rigid3 body_from_cam0;
};

// What depth against GNSS needs from a session: own-ship nav, the target tracks with their specs
// and the mounting. Loading never fails for a missing part: `unavailable` says which is missing.
struct TargetDepthInputs {
  std::string unavailable;  // why not; empty: available
  std::optional<NavTrack> nav;
  std::vector<std::pair<std::string, TargetTrack>> targets;
  std::vector<TargetBoatSpec> specs;
  std::vector<std::string> warnings;  // targets left out (no session.yaml target_boats entry)
};
TargetDepthInputs LoadTargetDepthInputs(const Session& session);

// One frame: `disparity` is the SGBM map of the rectified left image of `rect`.
// `registration`: the silhouette's shift (px) to use instead of registering it on this disparity
// map (a shift found with another calibration: a calibration far off in depth is not registered
// by the depth gate, but its hull is where a near-right one found it, to the pixel or so that
// the rectifications differ by).
DepthFrame MeasureTargetDepth(const DepthContext& ctx, const Rectification& rect,
                              const cv::Mat& disparity, int64_t t_ns,
                              const DepthVsGnssOptions& options = {},
                              const std::optional<cv::Point>& registration = std::nullopt);

// Simulated sessions: the same measurement against the true hull pose (truth/nav_truth.csv and
// truth/<target>_truth.csv, all in the simulator's NED), isolating the stereo error from the
// GNSS error. Pose tracks hold nav_from_X per sample time.
struct PoseTrack {
  std::vector<int64_t> t_ns;
  std::vector<Rigid3> nav_from_x;
  bool Covers(int64_t t) const { return !t_ns.empty() && t >= t_ns.front() && t <= t_ns.back(); }
  Rigid3 At(int64_t t) const;  // linear position, SLERP attitude
};
// truth/nav_truth.csv: #t,lat,lon,alt,roll,pitch,yaw,north,east,down -> nav_from_body.
PoseTrack ReadTruthNav(const std::string& path);
// truth/targetN_truth.csv: #t,lat,lon,alt,antenna n/e/d,hull n/e/d,roll,pitch,yaw -> nav_from_boat
// (hull-box centre).
PoseTrack ReadTruthTarget(const std::string& path);

DepthFrame MeasureTargetDepthTruth(const PoseTrack& nav_from_body, const PoseTrack& nav_from_boat,
                                   const Rigid3& body_from_cam0, const Eigen::Vector3d& size_m,
                                   const Rectification& rect, const cv::Mat& disparity,
                                   int64_t t_ns, const DepthVsGnssOptions& options = {});

std::vector<DepthBin> BinDepthFrames(const std::vector<DepthFrame>& frames,
                                     const DepthVsGnssOptions& options = {});

}  // namespace stereocal::eval
