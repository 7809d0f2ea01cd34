// calibration.json, the metadata file of a CALDIR (docs/formats.md; every key written by
// `stereocal calibrate` and `stereocal selfcal` is in docs/schemas/calibration.schema.json): the
// keys the suite shares, typed, and each method's own keys (residuals, triplets, board, ...)
// verbatim in `extra`.
//
//   Calibrators fill a CalibrationInfo and store ToJson() in Calibration::info.
//   WriteCalDir writes CalibrationFileJson(cal): the info passed through ParseCalibrationInfo and
//   ToJson, plus the keys the CALDIR writer owns (format, has_right, left, right,
//   right_from_left), set from the rig, and 'software' when the info has none.
//   ReadCalDir checks the file with ParseCalibrationInfo, so Calibration::info holds well-typed
//   shared keys; readers take the typed view with ParseCalibrationInfo(cal.info).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/version.h"

namespace stereocal {

struct Calibration;

inline constexpr const char* kCalibrationFormat = "stereocal-calibration/1";

// 'state': every parameter of the calibrated model by name with its value and 1-sigma (0: held
// fixed; NaN, written as null: unknown), and the covariance of the estimated ones.
struct CalibrationState {
  std::vector<std::string> names;
  std::vector<double> values, sigma;             // names order
  std::optional<std::vector<std::string>> free;  // selfcal: the parameters it estimated
  // covariance_names order when given (selfcal), else names order (calibrate); non-finite
  // entries are written as null.
  std::vector<std::vector<double>> covariance;
  std::optional<std::vector<std::string>> covariance_names;
  std::string covariance_note;            // units, order and scaling in words ("": not written)
  std::optional<double> variance_factor;  // selfcal: the a posteriori variance factor
  std::optional<double> baseline_m;       // selfcal: the baseline length it held fixed
  nlohmann::json extra = nlohmann::json::object();  // any other key, verbatim

  // 1-sigma of parameter `name` when the state has it and it is finite.
  std::optional<double> SigmaOf(const std::string& name) const;
  // The same for a reference-calibration name: `name` itself, else the self-calibration's
  // parameter that stands for it (SelfcalNameOfReference), so "right_from_left.ry" finds "yaw".
  std::optional<double> SigmaOfReferenceName(const std::string& name) const;
};

// The self-calibration parameter (selfcal/rig_state.h) a reference calibration's state name
// stands for, and the sign between them, to first order: the rotation vector of right_from_left
// is minus the (pitch, yaw, roll) of left_from_right about (x, y, z), its translation's y, z minus
// the right camera centre's (ty, tz). Intrinsics keep their names ("left.fx"); others map to
// themselves with sign +1.
std::pair<std::string, double> SelfcalNameOfReference(const std::string& reference_name);

struct CalibrationInfo {
  std::string format = kCalibrationFormat;
  // Empty strings and null JSON values are not written.
  std::string method;         // "sre", "epipolar", "reference: board detection, ..."
  std::string method_detail;  // selfcal: the method in words
  // The calibrator's build (core/version.h); written as the 'software' block. Files written
  // before the block have 'software_version' and 'software_git', read into it.
  SoftwareInfo software;
  std::string lens_model;  // mrcal name, e.g. "LENSMODEL_OPENCV5"
  nlohmann::json inputs;   // selfcal: {session, init, prior}
  nlohmann::json options;  // selfcal: the options as run
  std::optional<CalibrationState> state;
  std::optional<bool> accepted;  // selfcal: the do-no-harm verdict (selfcal/acceptance.h)
  nlohmann::json acceptance;     // selfcal: the verdict's figures and reasons
  nlohmann::json observability;  // selfcal: what the data see (the method's own layout)
  std::map<std::string, double> timings_s;  // wall-clock seconds per phase and "total"
  // Every other key, verbatim: the method's own (residuals, triplets, matches, board, per_view,
  // ...) and, when read from a file, the CALDIR writer's (software, has_right, left, right,
  // right_from_left).
  nlohmann::json extra = nlohmann::json::object();
};

// The typed view of a calibration.json object. InputError naming the key when a shared key has
// the wrong type (e.g. "'state.sigma' has 3 entries, 'state.names' 4"); unknown keys go to
// `extra`. A null or empty `j` gives an empty info.
CalibrationInfo ParseCalibrationInfo(const nlohmann::json& j);
nlohmann::json ToJson(const CalibrationInfo& info);

// The calibration.json WriteCalDir writes: cal.info through the typed view, with the writer's
// keys from the rig (docs/formats.md). std::invalid_argument when cal.info is not a JSON object
// or has a shared key of the wrong type (a calibrator's bug, not an input error).
nlohmann::json CalibrationFileJson(const Calibration& cal);

}  // namespace stereocal
