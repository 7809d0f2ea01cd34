// Typed JSON fields with the key path in every error (json_fields.h).
#include "core/json_fields.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace stereocal {

using nlohmann::json;

void BadJsonField(const std::string& key, const std::string& what) {
  throw InputError("'" + key + "' " + what);
}

std::string JsonString(const json& j, const std::string& key) {
  if (!j.is_string()) BadJsonField(key, "must be a string");
  return j.get<std::string>();
}

double JsonNumber(const json& j, const std::string& key) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!j.is_number()) BadJsonField(key, "must be a number");
  return j.get<double>();
}

bool JsonBool(const json& j, const std::string& key) {
  if (!j.is_boolean()) BadJsonField(key, "must be true or false");
  return j.get<bool>();
}

std::string JsonIndex(const std::string& key, size_t i) {
  return key + "[" + std::to_string(i) + "]";
}

std::vector<double> JsonNumbers(const json& j, const std::string& key) {
  if (!j.is_array()) BadJsonField(key, "must be an array of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < j.size(); ++i) out.push_back(JsonNumber(j[i], JsonIndex(key, i)));
  return out;
}

std::vector<std::string> JsonStrings(const json& j, const std::string& key) {
  if (!j.is_array()) BadJsonField(key, "must be an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < j.size(); ++i) out.push_back(JsonString(j[i], JsonIndex(key, i)));
  return out;
}

const json& JsonObject(const json& j, const std::string& key) {
  if (!j.is_object()) BadJsonField(key, "must be an object");
  return j;
}

const json& JsonArray(const json& j, const std::string& key) {
  if (!j.is_array()) BadJsonField(key, "must be an array");
  return j;
}

json JsonFiniteOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

void ReadJsonFields(const json& j, const std::string& path, const JsonFieldTable& fields,
                    const JsonOtherKey& other) {
  for (const auto& [key, value] : j.items()) {
    const std::string at = path.empty() ? key : path + "." + key;
    const auto field = fields.find(key);
    if (field != fields.end()) {
      field->second(value, at);
    } else {
      other(key, value, at);
    }
  }
}

JsonOtherKey RefuseJsonKey(const std::string& what) {
  return [what](const std::string&, const json&, const std::string& at) { BadJsonField(at, what); };
}

JsonOtherKey KeepJsonKey(json* extra) {
  return [extra](const std::string& key, const json& value, const std::string&) {
    (*extra)[key] = value;
  };
}

}  // namespace stereocal
