#pragma once
#include <nlohmann/json.hpp>
#include <string>
namespace stereocal {
std::string SoftwareVersion();  // e.g. "0.1.0"
std::string SoftwareGit();      // short git revision at configure time, or "unknown"

// The one software block of the JSON files the suite writes (calibration.json, summary.json):
// {"name": "stereocal", "version", "git"}.
struct SoftwareInfo {
  std::string name = "stereocal", version, git;
  bool empty() const { return version.empty() && git.empty(); }
};
SoftwareInfo CurrentSoftware();  // this build
nlohmann::json ToJson(const SoftwareInfo& software);
// InputError naming `key` ("'software.version' must be a string") on a wrong type; a missing
// name reads as "stereocal" (summary.json files written before the block had one).
SoftwareInfo ParseSoftware(const nlohmann::json& j, const std::string& key);
}  // namespace stereocal
