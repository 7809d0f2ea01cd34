// `stereocal compare` and the parameter table shared with `eval`: two calibrations side by side
// (values, 1-sigma from calibration.json when present, differences) and the projection difference
// per camera.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "eval/projection_diff.h"

namespace stereocal::eval {

struct ParameterRow {
  std::string name;  // e.g. "left.fx", "extr.ry_deg", "extr.tx_m"
  double value = 0;
  double sigma = -1;  // < 0: unknown
};

// Intrinsics of both cameras (mrcal order) and the extrinsics right_from_left as a rotation
// vector in degrees and a translation in metres; 1-sigma looked up in calibration.json.
std::vector<ParameterRow> ParameterTable(const Calibration& cal);

struct CompareOptions {
  std::string a, b, out;
  bool json = false;
  bool force = false;
  ProjectionDiffOptions diff;  // default focus radius min(W, H) / 6, as mrcal.projection_diff
  OpenCvReadOptions opencv;    // an OpenCV YAML input's image size and unit of T
  void Check() const;
};

// Writes OUT/parameters.csv, projection_diff_{left,right}.csv/.png, compare.json (atomically;
// RuntimeFailure naming a file that cannot be written); returns the JSON printed by --json:
// {"left": {...}, "right": {...} or null, "parameters": [...]}, each side as summary.json's
// projection differences (eval/summary.h, with focus_radius_px).
nlohmann::json RunCompare(const CompareOptions& options);

// Creates an output directory; refuses a non-empty existing one unless `force`.
void PrepareOutputDir(const std::string& dir, bool force);

}  // namespace stereocal::eval
