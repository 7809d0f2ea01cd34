#include "core/version.h"
namespace stereocal {
std::string SoftwareVersion() { return STEREOCAL_VERSION; }
std::string SoftwareGit() { return STEREOCAL_GIT; }
}  // namespace stereocal
