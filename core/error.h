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

// The data cannot support an estimate (e.g. a self-calibration whose matches all fail the range
// and parallax gates): thrown by a solver, caught by a caller that turns it into a "not accepted"
// answer with this message as the reason; uncaught it is a RuntimeFailure (exit 1).
class InsufficientData : public RuntimeFailure {
 public:
  using RuntimeFailure::RuntimeFailure;
};

class QualityFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "path: message", the form every input error uses.
inline InputError FileError(const std::string& path, const std::string& message) {
  return InputError(path + ": " + message);
}

// The one refusal to replace an existing output without --force: a file ("exists") or a folder
// with something in it ("exists and is not empty").
enum class ExistingOutput { kFile, kNonEmptyFolder };
inline InputError OverwriteRefused(const std::string& path,
                                   ExistingOutput what = ExistingOutput::kFile) {
  return FileError(
      path, std::string(what == ExistingOutput::kFile ? "exists" : "exists and is not empty") +
                "; use --force to overwrite it");
}

}  // namespace stereocal
