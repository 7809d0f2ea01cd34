// Disparity of one simulated-session frame against the simulator's truth, shared by `stereocal
// eval` and `stereocal regress`: ground truth from the truth depth (GroundTruthDisparity), the
// masks `all`, `textured` and `target` (the target boat's pixels), the metrics per mask.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"
#include "core/select.h"
#include "core/session.h"
#include "eval/depth_gnss.h"
#include "eval/disparity.h"
#include "eval/disparity_metrics.h"

namespace stereocal::eval {

// The true own-ship and hull poses of a simulated session (truth/nav_truth.csv,
// truth/<target>_truth.csv) with the hull sizes and the mounting from session.yaml. Empty
// (`nav` unset) when the session has no truth, no mounting or no nav truth.
struct SessionTruthTracks {
  std::optional<PoseTrack> nav;  // nav_from_body
  Rigid3 body_from_cam0;
  std::vector<std::string> target_names;
  std::vector<PoseTrack> targets;        // nav_from_boat (hull-box centre)
  std::vector<Eigen::Vector3d> sizes_m;  // hull box
};
SessionTruthTracks LoadSessionTruthTracks(const Session& session);

// truth/depth/cam0/<t_ns>.pfm as CV_32F (metres along the true left z axis), or nothing when the
// file does not exist. InputError when its size is not width x height.
std::optional<cv::Mat> ReadTruthDepth(const Session& session, int64_t t_ns, int width, int height);

struct SessionDisparityOptions {
  TextureMaskOptions texture;
  double target_margin_m =
      0.05;  // a pixel is the target's when its true point is this close to the hull box
};

struct SessionFrameTruth {
  cv::Mat gt, gt_dy;  // ground-truth disparity and vertical disparity (GroundTruthDisparity)
  cv::Mat textured;   // TexturedMask
  cv::Mat
      target;  // CV_8U, 255 where the true point lies on a target's hull box; empty without targets
};

// `left_rect` is the rectified left image, `sgbm` the matcher's settings (search range of the
// textured mask).
SessionFrameTruth SessionFrameGroundTruth(const RectificationMaps& maps, const StereoRig& test,
                                          const StereoRig& truth, const cv::Mat& truth_depth,
                                          const cv::Mat& left_rect, int64_t t_ns,
                                          const SessionTruthTracks& tracks, const SgbmOptions& sgbm,
                                          const SessionDisparityOptions& options = {});

// Adds the frame to the masks all, textured and (with targets) target.
void AddSessionFrame(MaskedDisparityMetrics* metrics, const cv::Mat& disparity,
                     const SessionFrameTruth& frame);

// {MASK: {METRIC: value}} for every mask of `metrics`.
nlohmann::json MaskedMetricsJson(
    const std::vector<std::pair<std::string, DisparityMetrics>>& metrics, bool with_counts = false);

}  // namespace stereocal::eval
