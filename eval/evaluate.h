// `stereocal eval`: every calibration of a session side by side (docs/evaluation-notes.md):
// projection difference to truth, rectification quality, SGBM disparity against truth, target depth
// against GNSS, stereo depth against sparse LiDAR depth (lidar0/). Writes OUT/summary.json
// (eval/summary.h, docs/schemas/summary.schema.json), CSVs and PNGs that report/make_report.py
// turns into report.html.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "eval/depth_gnss.h"
#include "eval/depth_lidar.h"
#include "eval/disparity.h"
#include "eval/projection_diff.h"
#include "eval/rectification.h"
#include "eval/summary.h"

namespace stereocal::eval {

// The documented defaults (docs/evaluation-notes.md, "Thresholds"); `--thresholds FILE` overrides.
struct EvalThresholds {
  double rect_median_abs_dy_px = 0.05;  // truth calibration level
  double depth_abs_error_sigmas =
      2.0;                         // per-bin median |error| <= 2 sqrt(sigma_Z^2 + sigma_GNSS^2)
  double depth_bias_sigmas = 1.0;  // per-bin |bias| <= 1 sqrt(sigma_Z^2 + sigma_GNSS^2)
};

struct EvalOptions {
  std::string session;
  std::vector<std::pair<std::string, std::string>> calibrations;  // name, CALDIR
  std::string out;
  int frames = 0;                           // 0: every stereo pair; else this many, evenly spaced
  std::optional<double> pair_tolerance_ms;  // stereo pairing; default: session.yaml's, else 2 ms
  bool force = false;
  bool include_truth = true;   // add `truth` when SESSION/truth/ exists
  double alpha = 0.0;          // rectification alpha
  ProjectionDiffOptions diff;  // default focus radius min(W, H) / 6, as mrcal.projection_diff
  RectificationQualityOptions rect;
  SgbmOptions sgbm;  // num_disparities 0 here would be invalid; default 256
  DepthVsGnssOptions depth;
  LidarDepthOptions lidar;  // sessions with lidar0/
  EvalThresholds thresholds;
  void Check() const;
};

// Parses "NAME=CALDIR" (InputError when malformed).
std::pair<std::string, std::string> ParseNamedCal(const std::string& arg);

// Thresholds file (YAML mapping with any of rect_median_abs_dy_px, depth_abs_error_sigmas,
// depth_bias_sigmas; missing keys keep the defaults). InputError "FILE[:LINE]: KEY: problem".
EvalThresholds LoadEvalThresholds(const std::string& path);

// One line per failing calibration of a summary, naming it and each failed figure against its
// limit; empty when every calibration passes.
std::string EvalFailures(const Summary& summary);

// Runs the evaluation; returns summary.json's contents (also written). Every output is written
// atomically; a write failure is a RuntimeFailure naming the file.
Summary RunEval(const EvalOptions& options);

}  // namespace stereocal::eval
