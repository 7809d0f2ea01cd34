#include "eval/compare.h"

#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include "core/calibration_json.h"
#include "core/error.h"
#include "core/lens_models.h"
#include "eval/output_files.h"
#include "eval/summary.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

void PrepareOutputDir(const std::string& dir, bool force) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw FileError(dir, "exists and is not a directory");
    if (!fs::is_empty(dir, ec) && !force)
      throw OverwriteRefused(dir, ExistingOutput::kNonEmptyFolder);
  }
  fs::create_directories(dir, ec);
  if (ec) throw FileError(dir, "cannot create: " + ec.message());
}

namespace {

// -1: the calibration gives no finite 1-sigma for the parameter.
double SigmaOrUnknown(const std::optional<double>& sigma) { return sigma ? *sigma : -1; }

}  // namespace

// The 1-sigma come from the typed state of calibration.json (core/calibration_json.h): the
// reference calibration's names, or the self-calibration's parameter standing for each
// (SelfcalNameOfReference: roll, pitch, yaw, ty, tz). Calibrations read from other formats have
// none; their converters (core/calibration_io*.cc) read no sigmas.
std::vector<ParameterRow> ParameterTable(const Calibration& cal) {
  const std::optional<CalibrationState> state = ParseCalibrationInfo(cal.info).state;
  auto sigma = [&](const std::string& name) {
    return state ? SigmaOrUnknown(state->SigmaOfReferenceName(name)) : -1.0;
  };
  std::vector<ParameterRow> rows;
  auto cam = [&](const CameraModel& c, const std::string& side) {
    for (size_t i = 0; i < c.intrinsics.size(); ++i) {
      const std::string name = side + "." + IntrinsicName(c.lens, static_cast<int>(i));
      rows.push_back({name, c.intrinsics[i], sigma(name)});
    }
  };
  cam(cal.rig.left, "left");
  if (!cal.has_right) return rows;
  cam(cal.rig.right, "right");
  double rt[6];
  cal.rig.right_from_left.ToRt(rt);
  const char* rn[3] = {"rx", "ry", "rz"};
  const char* tn[3] = {"tx", "ty", "tz"};
  for (int i = 0; i < 3; ++i) {
    const double s = sigma(std::string("right_from_left.") + rn[i]);  // radians
    rows.push_back({std::string("extr.") + rn[i] + "_deg", rt[i] * 180.0 / M_PI,
                    s >= 0 ? s * 180.0 / M_PI : -1});
  }
  for (int i = 0; i < 3; ++i)
    rows.push_back({std::string("extr.") + tn[i] + "_m", rt[3 + i],
                    sigma(std::string("right_from_left.") + tn[i])});
  return rows;
}

void CompareOptions::Check() const {
  if (a.empty() || b.empty()) throw InputError("compare: --a and --b are required");
  if (out.empty()) throw InputError("compare: --out is required");
  diff.Check();
  opencv.Check();
}

namespace {

nlohmann::json ParameterDiffs(const std::vector<ParameterRow>& ta,
                              const std::vector<ParameterRow>& tb, std::ostringstream* csv) {
  nlohmann::json params = nlohmann::json::array();
  *csv << "#name,a,sigma_a,b,sigma_b,b_minus_a,diff_over_sigma\n";
  csv->precision(12);
  for (const auto& ra : ta) {
    for (const auto& rb : tb) {
      if (ra.name != rb.name) continue;
      const double d = rb.value - ra.value;
      const double s = std::hypot(std::max(ra.sigma, 0.0), std::max(rb.sigma, 0.0));
      nlohmann::json p = {{"name", ra.name}, {"a", ra.value}, {"b", rb.value}, {"b_minus_a", d}};
      p["sigma_a"] = ra.sigma >= 0 ? nlohmann::json(ra.sigma) : nlohmann::json(nullptr);
      p["sigma_b"] = rb.sigma >= 0 ? nlohmann::json(rb.sigma) : nlohmann::json(nullptr);
      p["diff_over_sigma"] = s > 0 ? nlohmann::json(d / s) : nlohmann::json(nullptr);
      params.push_back(p);
      *csv << ra.name << "," << ra.value << "," << ra.sigma << "," << rb.value << "," << rb.sigma
           << "," << d << "," << (s > 0 ? d / s : std::nan("")) << "\n";
    }
  }
  return params;
}

nlohmann::json CompareCamera(const CameraModel& a, const CameraModel& b, const CompareOptions& o,
                             const std::string& side) {
  const ProjectionDiffResult d = ProjectionDiff(a, b, o.diff);
  WriteProjectionDiffCsv(o.out + "/projection_diff_" + side + ".csv", d);
  WriteProjectionDiffPng(o.out + "/projection_diff_" + side + ".png", d, side);
  return ToJson(SummarizeProjectionDiff(d));
}

}  // namespace

nlohmann::json RunCompare(const CompareOptions& o) {
  o.Check();
  const Calibration ca = ReadAnyCalibration(o.a, o.opencv);
  const Calibration cb = ReadAnyCalibration(o.b, o.opencv);
  if (!ca.rig.left.SameSize(cb.rig.left) ||
      (ca.has_right && cb.has_right && !ca.rig.right.SameSize(cb.rig.right))) {
    throw InputError(o.b + ": image size " + std::to_string(cb.rig.left.width) + "x" +
                     std::to_string(cb.rig.left.height) + " differs from " + o.a + " (" +
                     std::to_string(ca.rig.left.width) + "x" + std::to_string(ca.rig.left.height) +
                     ")");
  }
  PrepareOutputDir(o.out, o.force);
  std::ostringstream csv;
  nlohmann::json j;
  const nlohmann::json params = ParameterDiffs(ParameterTable(ca), ParameterTable(cb), &csv);
  WriteOutputText(o.out + "/parameters.csv", csv.str());
  j["left"] = CompareCamera(ca.rig.left, cb.rig.left, o, "left");
  j["right"] = ca.has_right && cb.has_right ? CompareCamera(ca.rig.right, cb.rig.right, o, "right")
                                            : nlohmann::json(nullptr);
  j["parameters"] = params;
  WriteOutputText(o.out + "/compare.json", j.dump(2) + "\n");
  return j;
}

}  // namespace stereocal::eval
