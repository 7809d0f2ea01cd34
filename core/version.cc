#include "core/version.h"

#include "core/json_fields.h"

namespace stereocal {
std::string SoftwareVersion() { return STEREOCAL_VERSION; }
std::string SoftwareGit() { return STEREOCAL_GIT; }

SoftwareInfo CurrentSoftware() { return {"stereocal", SoftwareVersion(), SoftwareGit()}; }

nlohmann::json ToJson(const SoftwareInfo& s) {
  return {{"name", s.name}, {"version", s.version}, {"git", s.git}};
}

SoftwareInfo ParseSoftware(const nlohmann::json& j, const std::string& key) {
  JsonObject(j, key);
  SoftwareInfo s;
  for (const auto& [k, value] : j.items()) {
    const std::string at = key + "." + k;
    if (k == "name") {
      s.name = JsonString(value, at);
    } else if (k == "version") {
      s.version = JsonString(value, at);
    } else if (k == "git") {
      s.git = JsonString(value, at);
    } else {
      BadJsonField(at, "is not a key of the software block (name, version, git)");
    }
  }
  return s;
}
}  // namespace stereocal
