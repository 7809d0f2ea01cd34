// Typed fields of the JSON files the suite reads back (calibration.json and its parts): each
// throws InputError("'KEY' what is wrong") naming the key path, so a caller that knows the file
// prefixes its name. One set for every typed reader (core/calibration_json.h,
// selfcal/observability.h).
#pragma once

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

}  // namespace stereocal
