// --pair-tolerance-ms, shared by every command that reads a session: it overrides session.yaml's
// pair_tolerance_ms (written by import-bag), which overrides the 2 ms default.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>

namespace stereocal::apps {

inline void AddPairToleranceOption(CLI::App* cmd, std::optional<double>* pair_tolerance_ms) {
  cmd->add_option_function<double>(
      "--pair-tolerance-ms", [pair_tolerance_ms](const double& v) { *pair_tolerance_ms = v; },
      "max |t_right - t_left| of a stereo pair, ms (default: session.yaml pair_tolerance_ms, "
      "else 2)");
}

}  // namespace stereocal::apps
