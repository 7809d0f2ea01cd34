// `stereocal compare` and the parameter table shared with `eval`: two calibrations side by side
// (values, 1-sigma from calibration.json when present, differences) and the projection difference
// per camera.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "eval/projection_diff.h"

namespace stereocal {

struct ParameterRow {
  std::string name;   // e.g. "left.fx", "extr.ry_deg", "extr.tx_m"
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
  ProjectionDiffOptions diff;
  void Check() const;
};

// Writes OUT/parameters.csv, projection_diff_{left,right}.csv/.png, compare.json; returns the
// JSON printed by --json: {"left": {...}, "right": {...}, "parameters": [...]}.
nlohmann::json RunCompare(const CompareOptions& options);

// Projection difference as JSON {"median_px", "p95_px", "max_px", "mean_px", "valid"}.
nlohmann::json ProjectionDiffJson(const ProjectionDiffResult& r);

// Creates an output directory; refuses a non-empty existing one unless `force`.
void PrepareOutputDir(const std::string& dir, bool force);

}  // namespace stereocal
