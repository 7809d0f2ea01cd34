// `stereocal regress`: the disparity-quality gate (docs/regression.md). A suite of cases with
// ground truth (rectified pairs such as Middlebury's, and simulated sessions rectified with a
// named calibration) is run; each case's metrics per mask are compared with a committed baseline
// by a one-sided gate (fail only when worse by more than the tolerance).
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "eval/disparity.h"
#include "eval/disparity_metrics.h"

namespace stereocal::eval {

// A session: a folder, or a simulator preset rendered on first use (seed, first `frames` pairs).
struct RegressSessionSpec {
  std::string dir;
  std::string preset;
  int seed = 1;
  int frames = 0;
};

struct RegressCase {
  std::string name;
  bool is_session = false;
  // Rectified pair + ground truth (paths resolved against the suite file's folder).
  std::string left, right, gt, mask;
  double gt_scale = 0;  // disparity = stored value / gt_scale; stored 0 = unknown
  int border_px = 0;    // ignored image border
  // Session + calibration: `truth` (the session's truth/), `reference` (the suite's onshore
  // reference, calibrated), or a CALDIR path.
  RegressSessionSpec session;
  std::string calibration;
  int eval_frames = 0;  // 0: every pair of the session; else this many, evenly spaced
  SgbmOptions sgbm;
  std::map<std::string, double> tolerances;  // "METRIC" or "MASK.METRIC"
};

struct RegressSuite {
  std::string path;
  std::vector<RegressCase> cases;
  RegressSessionSpec reference{"", "onshore", 1, 10};  // the session `reference` is calibrated on
  std::map<std::string, double> tolerances;
};

// Reads and validates a suite file: unknown keys, wrong types, missing files, image/mask/ground
// truth sizes that differ, a gt_scale that puts the ground truth outside the search range ->
// InputError "SUITE[:LINE]: case 'NAME'.KEY: problem" (core/yaml_reader.h).
RegressSuite LoadRegressSuite(const std::string& path);

// A pair case's ground truth (CV_32F px, NaN = unknown): PGM/PNG (8 or 16 bit) or PFM, divided
// by gt_scale.
cv::Mat RegressPairGroundTruth(const RegressCase& c, const std::string& suite_path);

// Default tolerance of a metric: bad/D1/density +-1 point, pixel errors 0.25 px, median |dy|
// 0.02 px, target depth error 0.05 m; overridden by the suite's and the case's `tolerances`.
double RegressTolerance(const RegressSuite& suite, const RegressCase& c, const std::string& mask,
                        const std::string& metric);

// Makes simulated inputs (the CLI implements these with the simulator and `stereocal calibrate`;
// eval does not depend on them). Each returns a folder.
struct RegressProviders {
  std::function<std::string(const RegressSessionSpec&)> session;  // rendered session (cached)
  std::function<std::string(const RegressSessionSpec&)>
      reference;  // CALDIR calibrated on it (cached)
};

struct RegressOptions {
  std::string suite;
  std::string baseline;
  std::string out;  // HTML page, images, raw disparity/ground truth per case
  bool update = false;
  bool force = false;
  int jobs = 1;
  void Check() const;
};

// Metrics of a case: mask -> [(metric, value)], in the documented order.
using CaseMetrics =
    std::vector<std::pair<std::string, std::vector<std::pair<std::string, double>>>>;

struct RegressCaseResult {
  std::string name;
  std::string status;  // pass | worse | better | recorded | error
  std::string error;   // status error: what failed
  CaseMetrics metrics;
  nlohmann::json inputs =
      nlohmann::json::object();  // files the case read (session, calibration, gt)
  double seconds = 0;
};

struct RegressChange {  // one metric beyond its tolerance
  std::string case_name, mask, metric;
  double old_value = 0, new_value = 0, tolerance = 0;
};

struct RegressResult {
  std::vector<RegressCaseResult> cases;
  std::vector<RegressChange> worse, better;
  std::vector<RegressChange> refused;  // --update without --force: worse values not recorded
  bool baseline_written = false;
  std::string baseline_note;  // what happened to the baseline file
  double wall_seconds = 0;
  bool pass() const;
  int errors() const;
  nlohmann::json ToJson() const;  // {"cases": [{"name", "status", "metrics"}], "pass"}
};

RegressResult RunRegress(const RegressOptions& options, const RegressProviders& providers);

// --out's index.html: self-contained (images inline), the report's look, names HTML-escaped.
void WriteRegressHtml(const std::string& path, const RegressSuite& suite,
                      const RegressResult& result);

// Human-readable tables (cases, worse, better) for the terminal.
std::string RegressReportText(const RegressResult& result);

}  // namespace stereocal::eval
