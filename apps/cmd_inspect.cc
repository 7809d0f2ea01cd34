// stereocal inspect --session DIR [--json] [--strict] [--pair-tolerance-ms MS]
// Validates a whole session folder and prints a summary (logic in core/session_inspect.cc).
#include <cmath>
#include <iostream>
#include <string>

#include "apps/commands.h"
#include "apps/pair_tolerance.h"
#include "core/error.h"
#include "core/session.h"

namespace stereocal::apps {

namespace {
struct InspectArgs {
  std::string session;
  bool json = false;
  bool strict = false;
  std::optional<double> pair_tolerance_ms;
};

void AddInspectOptions(CLI::App* cmd, InspectArgs* args) {
  cmd->add_option("--session", args->session, "session folder")->required();
  cmd->add_flag("--json", args->json, "print the summary as JSON on stdout");
  cmd->add_flag("--strict", args->strict,
                "treat warnings (e.g. nav not covering every pair) as errors");
  AddPairToleranceOption(cmd, &args->pair_tolerance_ms);
}

int RunInspect(const InspectArgs& args) {
  const SessionInspection r = InspectSession(args.session, args.pair_tolerance_ms);
  std::cout << (args.json ? r.ToJson() + "\n" : r.ToText());
  if (args.strict && !r.warnings.empty()) {
    throw InputError(args.session + ": " + std::to_string(r.warnings.size()) +
                     " warning(s) with --strict, first: " + r.warnings.front());
  }
  return 0;
}

}  // namespace

void AddInspectCommand(CLI::App& root, Runner* run) {
  AddCommand<InspectArgs>(
      root, run, "inspect",
      "validate a session folder (session.yaml, frames, images, nav, targets) and summarise it",
      AddInspectOptions, RunInspect);
}

}  // namespace stereocal::apps
