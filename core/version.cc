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
  ReadJsonFields(j, key,
                 {{"name", JsonInto(&s.name, JsonString)},
                  {"version", JsonInto(&s.version, JsonString)},
                  {"git", JsonInto(&s.git, JsonString)}},
                 RefuseJsonKey("is not a key of the software block (name, version, git)"));
  return s;
}
}  // namespace stereocal
