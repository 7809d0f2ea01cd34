// Shared test helpers: temporary folders, writing files, expected input errors, running the CLI,
// JSON Schema checks, central differences. One copy of each for every test folder.
#pragma once

#include <sys/wait.h>

#include <Eigen/Core>
#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

// Ends a test that cannot run (a missing tool or package): CTest reports it as skipped through
// the SKIP_REGULAR_EXPRESSION tests/CMakeLists.txt sets, never as passed.
#define STEREOCAL_SKIP(reason)                                   \
  do {                                                           \
    std::cout << "STEREOCAL-SKIPPED: " << (reason) << std::endl; \
    return;                                                      \
  } while (0)

namespace stereocal::test {

// A fresh empty directory under the build tree's tests/tmp, removed at destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "t") {
    static std::mt19937_64 rng(std::random_device{}());
    path_ = (std::filesystem::current_path() / "tmp" /
             (tag + "-" + std::to_string(rng() % 1000000000ULL)))
                .string();
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    if (!std::getenv("STEREOCAL_KEEP_TMP")) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Writes `text` to `path` byte for byte (making the parent folders) and returns `path`.
inline std::string WriteFile(const std::string& path, const std::string& text) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

// Expects `f` to throw InputError whose message contains every string in `parts`.
template <typename F>
void ExpectInputError(F f, const std::vector<std::string>& parts) {
  try {
    f();
    FAIL("no InputError thrown");
  } catch (const InputError& e) {
    const std::string msg = e.what();
    INFO("message: " << msg);
    for (const std::string& p : parts) CHECK(msg.find(p) != std::string::npos);
  }
}

// The message of the InputError `f` throws, or "" when it throws none (for checks that some
// inputs pass and others fail).
inline std::string InputErrorMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The message of the InputError `f` throws; fails the test when it throws none.
inline std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("no InputError thrown");
  return "";
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command, capturing stdout+stderr.
inline CommandResult Run(const std::string& command) {
  CommandResult r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The stereocal CLI with arguments.
inline CommandResult RunCli(const std::string& args) {
  return Run(std::string(STEREOCAL_CLI) + " " + args);
}

inline std::string SourcePath(const std::string& relative) {
  return std::string(STEREOCAL_SOURCE_DIR) + "/" + relative;
}

// The first `frames` stereo pairs of a simulator preset as a session folder at `out`, through the
// CLI (2 threads, quiet); the test stops when the simulator fails.
inline void SimulateSession(const std::string& out, const std::string& preset, int frames) {
  const CommandResult r = RunCli("simulate --preset " + preset + " --frames " +
                                 std::to_string(frames) + " --threads 2 --quiet --out " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
}

// Validates a written JSON file against docs/schemas/<schema>.schema.json with the independent
// validator (tools/validate_json.py, python3-jsonschema). Exit code 0 valid, 3 invalid, 2
// unreadable; the output names each offending path.
inline CommandResult ValidateJson(const std::string& schema, const std::string& json_path) {
  return Run(std::string(STEREOCAL_PYTHON) + " " + SourcePath("tools/validate_json.py") + " " +
             SourcePath("docs/schemas/" + schema + ".schema.json") + " '" + json_path + "'");
}

// Central-difference Jacobian of f: R^n -> R^m at x, step h (relative to max(1, |x_i|)).
inline Eigen::MatrixXd NumericJacobian(
    const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x,
    double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (int i = 0; i < x.size(); ++i) {
    const double step = h * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += step;
    xm[i] -= step;
    J.col(i) = (f(xp) - f(xm)) / (2 * step);
  }
  return J;
}

}  // namespace stereocal::test
