#pragma once
#include <string>
namespace stereocal {
std::string SoftwareVersion();  // e.g. "0.1.0"
std::string SoftwareGit();      // short git revision at configure time, or "unknown"
}  // namespace stereocal
