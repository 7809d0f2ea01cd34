// stereocal demo (placeholder until its issue lands: says so and exits 1).
#include <iostream>

#include "apps/commands.h"

namespace stereocal::apps {

void AddDemoCommand(CLI::App& root, Runner* run) {
  CLI::App* cmd = root.add_subcommand("demo", "not yet available in this build");
  cmd->allow_extras();
  cmd->callback([run] {
    *run = [] {
      std::cerr << "stereocal demo: not implemented in this build\n";
      return 1;
    };
  });
}

}  // namespace stereocal::apps
