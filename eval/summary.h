// summary.json of `stereocal eval` (schema id "stereocal-summary/1"): the typed form and its one
// JSON mapping. docs/schemas/summary.schema.json describes every key written here; the report
// (report/make_report.py), the nightly index (report/make_index.py) and the CLI read only those.
//
// Figures that can be undefined (no match, no ground truth, an empty bin) are NaN here and null in
// the JSON; optional sections are std::optional here and absent (or null where the schema says so)
// in the JSON.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/version.h"
#include "eval/depth_gnss.h"
#include "eval/depth_lidar.h"
#include "eval/disparity_metrics.h"
#include "eval/projection_diff.h"

namespace stereocal::eval {

inline constexpr const char kSummarySchemaId[] = "stereocal-summary/1";

// One projection difference (mrcal's method): also compare.json's `left`/`right`.
struct ProjectionDiffSummary {
  double median_px = 0, p95_px = 0, max_px = 0, mean_px = 0;
  int valid = 0;  // grid points where both models project
  int grid_width = 0, grid_height = 0;
  std::optional<double> focus_radius_px;  // the implied-rotation fit's radius; unset: whole imager
};

struct ProjectionDiffToTruth {
  ProjectionDiffSummary left, right;
};

// The rectified virtual camera (core/rectify.h).
struct RectifiedCameraSummary {
  double f_px = 0, baseline_m = 0, cx = 0, cy = 0;
};

// Vertical disparity of refined SIFT matches in the rectified pair (eval/rectification.h), and the
// true |dy| of the geometry on simulated sessions.
struct RectificationSummary {
  double median_abs_dy_px = 0, rms_dy_px = 0, frac_dy_ge_1px = 0, signed_median_dy_px = 0;
  long long matches = 0, raw_matches = 0;
  std::vector<double> poly_dy;  // c0..c5 of the dy surface; empty with too few matches
  double poly_rms_px = 0;
  double true_median_abs_dy_px = 0, true_p95_abs_dy_px = 0;
};

// SGBM against the ground truth of simulated sessions: the `all` mask's figures at the top level
// (with bad3_pct), every mask in `masks` (with pixel counts).
struct DisparitySummary {
  DisparityMetrics all;
  int frames = 0;
  std::string variant;
  std::map<std::string, DisparityMetrics> masks;
};

struct DepthBinSummary {
  DepthBin bin;
  bool pass = true;  // median |error| and |bias| within the thresholds' bands
};

struct DepthSection {
  int frames = 0;  // frames with a measurement
  std::vector<DepthBinSummary> bins;
  std::string note;  // empty: no note
};

// Stereo against sparse LiDAR depth (eval/depth_lidar.h), sessions with lidar0/ only.
struct LidarSection {
  int frames = 0;        // frames with a LiDAR scan
  long long points = 0;  // LiDAR points in the rectified images
  // The LiDAR points as ground truth, in the disparity section's keys (mask `all`); unset
  // without a frame.
  std::optional<DisparitySummary> disparity;
  std::vector<LidarRatioBin> bins;
  LidarRatioFit fit;
  std::string note;  // empty: no note
};

struct CalibrationChecks {
  bool rect_median_abs_dy = true;
  bool depth_bins = true;
  std::optional<bool> depth_truth_bins;  // simulated sessions with targets only
};

// clang-tidy 14 reports its implicit special members as throwing; every member is a standard
// container, optional or nlohmann::json, whose moves do not throw.
// NOLINTNEXTLINE(bugprone-exception-escape)
struct CalibrationSummary {
  std::string dir;                    // absolute CALDIR
  std::optional<std::string> method;  // calibration.json `method`; null when it has none
  std::optional<bool> accepted;       // a self-calibration's do-no-harm verdict
  nlohmann::json acceptance;          // calibration.json `acceptance` as written (null: none)
  std::optional<ProjectionDiffToTruth> projection_diff_to_truth;  // null without truth
  RectifiedCameraSummary rectified;
  std::optional<int64_t> representative_frame_ns;
  RectificationSummary rectification;
  std::optional<DisparitySummary> disparity;  // null without truth depth
  DepthSection depth_vs_gnss;
  std::optional<DepthSection> depth_vs_truth_target;
  std::optional<LidarSection> depth_vs_lidar;  // absent without lidar0/
  CalibrationChecks checks;
  bool pass = true;
  std::map<std::string, double> calibration_timings_s;  // calibration.json `timings_s`
  int frames_used = 0;
};

// Seconds per calibration spent in each phase of the evaluation.
struct EvalTimings {
  double rectification_quality_s = 0, sgbm_s = 0, ground_truth_s = 0, depth_s = 0, total_s = 0;
};

struct SummaryThresholds {
  double rect_median_abs_dy_px = 0, depth_abs_error_sigmas = 0, depth_bias_sigmas = 0;
  double sigma_d_px = 0;  // disparity noise of the theoretical depth band
};

// One figure on which the self-calibrations of a summary are compared with the truth: each one's
// distance to the truth (the projection difference itself; for rectification |dy| and the depth
// bias per range bin, the distance to the truth calibration's own figure) and the closest.
struct CloserToTruth {
  std::string figure;  // in words with its unit, e.g. "projection diff to truth, left median [px]"
  std::string closer;  // the calibration's name
  std::map<std::string, double> distance_to_truth;
};

struct Summary {
  std::string session, session_dir;
  SoftwareInfo software;  // the build that ran the evaluation
  int image_width = 0, image_height = 0;
  long long frames_total = 0, frames_selected = 0, frames_missing = 0;
  SummaryThresholds thresholds;
  bool depth_available = false;
  std::string depth_note;  // why depth vs GNSS was not evaluated; empty when it was
  std::map<std::string, CalibrationSummary> calibrations;
  std::map<std::string, EvalTimings> timings;
  // Figures on which at least two self-calibrations (calibrations with a do-no-harm verdict or a
  // selfcal method) and the truth have a value (CompareWithTruth).
  std::vector<CloserToTruth> closer_to_truth;
  double total_s = 0;
  bool pass = true;
};

// Which self-calibration of `s` is closer to the calibration named "truth", figure by figure;
// empty without a truth or with fewer than two self-calibrations.
std::vector<CloserToTruth> CompareWithTruth(const Summary& s);

ProjectionDiffSummary SummarizeProjectionDiff(const ProjectionDiffResult& r);

nlohmann::json ToJson(const ProjectionDiffSummary& p);
nlohmann::json ToJson(const Summary& s);

// The inverse of ToJson; InputError "WHERE: KEY: problem" for a missing key or a wrong type.
Summary SummaryFromJson(const nlohmann::json& j, const std::string& where);

// Reads and parses SUMMARY.json (InputError naming the file).
Summary ReadSummary(const std::string& path);

}  // namespace stereocal::eval
