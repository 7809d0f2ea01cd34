// Typed fields of the JSON files the suite reads back (calibration.json and its parts): each
// throws InputError("'KEY' what is wrong") naming the key path, so a caller that knows the file
// prefixes its name. One set for every typed reader (core/calibration_json.h,
// selfcal/observability.h).
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace stereocal {

[[noreturn]] void BadJsonField(const std::string& key, const std::string& what);

std::string JsonString(const nlohmann::json& j, const std::string& key);
// A number; null reads as NaN (nlohmann::json writes non-finite doubles as null).
double JsonNumber(const nlohmann::json& j, const std::string& key);
bool JsonBool(const nlohmann::json& j, const std::string& key);
std::vector<double> JsonNumbers(const nlohmann::json& j, const std::string& key);
std::vector<std::string> JsonStrings(const nlohmann::json& j, const std::string& key);
const nlohmann::json& JsonObject(const nlohmann::json& j, const std::string& key);
const nlohmann::json& JsonArray(const nlohmann::json& j, const std::string& key);
// `key + "[i]"`, the path of an array element.
std::string JsonIndex(const std::string& key, size_t i);
// A finite number, or null: how the suite writes a sigma that may be unbounded.
nlohmann::json JsonFiniteOrNull(double v);

// A table-driven object reader: each key the object may hold, with what reads its value (given
// the value and its key path). The readers own the targets, so one table serves any struct.
using JsonFieldRead = std::function<void(const nlohmann::json& value, const std::string& at)>;
using JsonFieldTable = std::map<std::string, JsonFieldRead>;
// What to do with a key the table does not hold: refuse it, or keep it.
using JsonOtherKey =
    std::function<void(const std::string& key, const nlohmann::json& value, const std::string& at)>;

// Reads every key of `j` (its path `path`, "" at the top level: the keys' paths are then the keys
// themselves) in the object's own order, through `fields` or else `other`.
void ReadJsonFields(const nlohmann::json& j, const std::string& path, const JsonFieldTable& fields,
                    const JsonOtherKey& other);
// `other` that refuses the key: "'PATH.KEY' what".
JsonOtherKey RefuseJsonKey(const std::string& what);
// `other` that keeps the key and its value in `extra` (a file's keys this reader does not know).
JsonOtherKey KeepJsonKey(nlohmann::json* extra);

// The table entry `*target = read(value, at)`.
template <typename T, typename R>
JsonFieldRead JsonInto(T* target, R (*read)(const nlohmann::json&, const std::string&)) {
  return [target, read](const nlohmann::json& value, const std::string& at) {
    *target = read(value, at);
  };
}

}  // namespace stereocal
