// calibration.json: the typed shared keys and the CALDIR writer's own (calibration_json.h).
#include "core/calibration_json.h"

#include <cmath>
#include <stdexcept>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/json_fields.h"
#include "core/lens_models.h"
#include "core/version.h"

namespace stereocal {

namespace {

using nlohmann::json;

void CheckSameLength(const CalibrationState& s) {
  auto check = [&](size_t n, const char* key) {
    if (n != s.names.size())
      BadJsonField(
          std::string("state.") + key,
          "has " + std::to_string(n) + " entries, 'state.names' " + std::to_string(s.names.size()));
  };
  check(s.values.size(), "values");
  check(s.sigma.size(), "sigma");
}

std::vector<std::vector<double>> CovarianceRows(const json& value, const std::string& path) {
  if (!value.is_array()) BadJsonField(path, "must be an array of rows");
  std::vector<std::vector<double>> rows;
  for (size_t r = 0; r < value.size(); ++r)
    rows.push_back(JsonNumbers(value[r], path + "[" + std::to_string(r) + "]"));
  return rows;
}

CalibrationState ParseState(const json& j, const std::string& path) {
  JsonObject(j, path);
  CalibrationState s;
  ReadJsonFields(j, path,
                 {{"names", JsonInto(&s.names, JsonStrings)},
                  {"values", JsonInto(&s.values, JsonNumbers)},
                  {"sigma", JsonInto(&s.sigma, JsonNumbers)},
                  {"free", JsonInto(&s.free, JsonStrings)},
                  {"covariance", JsonInto(&s.covariance, CovarianceRows)},
                  {"covariance_names", JsonInto(&s.covariance_names, JsonStrings)},
                  {"covariance_note", JsonInto(&s.covariance_note, JsonString)},
                  {"variance_factor", JsonInto(&s.variance_factor, JsonNumber)},
                  {"baseline_m", JsonInto(&s.baseline_m, JsonNumber)}},
                 KeepJsonKey(&s.extra));
  CheckSameLength(s);
  return s;
}

json StateJson(const CalibrationState& s) {
  json j = s.extra.is_object() ? s.extra : json::object();
  j["names"] = s.names;
  j["values"] = s.values;
  j["sigma"] = s.sigma;
  j["covariance"] = s.covariance;
  if (s.free) j["free"] = *s.free;
  if (s.covariance_names) j["covariance_names"] = *s.covariance_names;
  if (!s.covariance_note.empty()) j["covariance_note"] = s.covariance_note;
  if (s.variance_factor) j["variance_factor"] = *s.variance_factor;
  if (s.baseline_m) j["baseline_m"] = *s.baseline_m;
  return j;
}

std::map<std::string, double> TimingsOf(const json& j, const std::string& path) {
  JsonObject(j, path);
  std::map<std::string, double> out;
  for (const auto& [key, value] : j.items()) out[key] = JsonNumber(value, path + "." + key);
  return out;
}

json CameraJson(const CameraModel& camera) {
  json names = json::array();
  for (size_t i = 0; i < camera.intrinsics.size(); ++i)
    names.push_back(IntrinsicName(camera.lens, static_cast<int>(i)));
  return {{"lensmodel", LensModelName(camera.lens)},
          {"intrinsics", camera.intrinsics},
          {"intrinsic_names", names},
          {"image_size", {camera.width, camera.height}}};
}

json RightFromLeftJson(const Rigid3& right_from_left) {
  double rt[6];
  right_from_left.ToRt(rt);
  const Eigen::Quaterniond& q = right_from_left.rotation;
  const Eigen::Vector3d& t = right_from_left.translation;
  return {{"rt", std::vector<double>(rt, rt + 6)},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"translation_m", {t.x(), t.y(), t.z()}},
          {"baseline_m", t.norm()}};
}

}  // namespace

std::optional<double> CalibrationState::SigmaOf(const std::string& name) const {
  for (size_t i = 0; i < names.size() && i < sigma.size(); ++i)
    if (names[i] == name && std::isfinite(sigma[i])) return sigma[i];
  return std::nullopt;
}

std::optional<double> CalibrationState::SigmaOfReferenceName(const std::string& name) const {
  const std::optional<double> own = SigmaOf(name);
  return own ? own : SigmaOf(SelfcalNameOfReference(name).first);
}

std::pair<std::string, double> SelfcalNameOfReference(const std::string& name) {
  if (name == "right_from_left.rx") return {"pitch", -1};
  if (name == "right_from_left.ry") return {"yaw", -1};
  if (name == "right_from_left.rz") return {"roll", -1};
  if (name == "right_from_left.ty") return {"ty", -1};
  if (name == "right_from_left.tz") return {"tz", -1};
  return {name, 1};
}

CalibrationInfo ParseCalibrationInfo(const json& j) {
  CalibrationInfo info;
  SoftwareInfo legacy;
  if (j.is_null()) return info;
  if (!j.is_object()) throw InputError("must hold a JSON object");
  ReadJsonFields(j, "",
                 {{"format", JsonInto(&info.format, JsonString)},
                  {"method", JsonInto(&info.method, JsonString)},
                  {"method_detail", JsonInto(&info.method_detail, JsonString)},
                  {"software", JsonInto(&info.software, ParseSoftware)},
                  {"software_version", JsonInto(&legacy.version, JsonString)},  // before 'software'
                  {"software_git", JsonInto(&legacy.git, JsonString)},
                  {"lens_model", JsonInto(&info.lens_model, JsonString)},
                  {"inputs", JsonInto(&info.inputs, JsonObject)},
                  {"options", JsonInto(&info.options, JsonObject)},
                  {"state", JsonInto(&info.state, ParseState)},
                  {"accepted", JsonInto(&info.accepted, JsonBool)},
                  {"acceptance", JsonInto(&info.acceptance, JsonObject)},
                  {"observability", JsonInto(&info.observability, JsonObject)},
                  {"timings_s", JsonInto(&info.timings_s, TimingsOf)}},
                 KeepJsonKey(&info.extra));
  if (info.software.empty()) info.software = legacy;
  return info;
}

json ToJson(const CalibrationInfo& info) {
  json j = info.extra.is_object() ? info.extra : json::object();
  j["format"] = info.format;
  const std::pair<const char*, const std::string*> strings[] = {
      {"method", &info.method},
      {"method_detail", &info.method_detail},
      {"lens_model", &info.lens_model}};
  for (const auto& [key, value] : strings)
    if (!value->empty()) j[key] = *value;
  const std::pair<const char*, const json*> objects[] = {{"inputs", &info.inputs},
                                                         {"options", &info.options},
                                                         {"acceptance", &info.acceptance},
                                                         {"observability", &info.observability}};
  for (const auto& [key, value] : objects)
    if (!value->is_null()) j[key] = *value;
  if (!info.software.empty()) j["software"] = ToJson(info.software);
  if (info.state) j["state"] = StateJson(*info.state);
  if (info.accepted) j["accepted"] = *info.accepted;
  if (!info.timings_s.empty()) j["timings_s"] = info.timings_s;
  return j;
}

json CalibrationFileJson(const Calibration& cal) {
  json j;
  try {
    j = ToJson(ParseCalibrationInfo(cal.info));
  } catch (const InputError& e) {
    throw std::invalid_argument(std::string("Calibration::info: ") + e.what());
  }
  j["format"] = kCalibrationFormat;
  if (!j.contains("software")) j["software"] = ToJson(CurrentSoftware());
  j["has_right"] = cal.has_right;
  j["left"] = CameraJson(cal.rig.left);
  if (cal.has_right) {
    j["right"] = CameraJson(cal.rig.right);
    j["right_from_left"] = RightFromLeftJson(cal.rig.right_from_left);
  } else {
    j.erase("right");
    j.erase("right_from_left");
  }
  return j;
}

}  // namespace stereocal
