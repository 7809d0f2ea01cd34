// Error kinds shared by every module. The CLI maps them to exit codes (docs/conventions.md):
// InputError -> 2 (usage or input: names the file and what is wrong), RuntimeFailure -> 1
// (a computation failed, e.g. a solve did not converge), QualityFailure -> 3 (a threshold or a
// regression baseline failed).
#pragma once

#include <stdexcept>
#include <string>

namespace stereocal {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class QualityFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "path: message", the form every input error uses.
inline InputError FileError(const std::string& path, const std::string& message) {
  return InputError(path + ": " + message);
}

}  // namespace stereocal
