// stereocal selfcal (placeholder until its issue lands: says so and exits 1).
#include <iostream>

#include "apps/commands.h"

namespace stereocal::apps {

void AddSelfcalCommand(CLI::App& root, Runner* run) {
  CLI::App* cmd = root.add_subcommand("selfcal", "not yet available in this build");
  cmd->allow_extras();
  cmd->callback([run] {
    *run = [] {
      std::cerr << "stereocal selfcal: not implemented in this build\n";
      return 1;
    };
  });
}

}  // namespace stereocal::apps
