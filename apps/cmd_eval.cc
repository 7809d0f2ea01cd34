// stereocal eval (placeholder until its issue lands: says so and exits 1).
#include <iostream>

#include "apps/commands.h"

namespace stereocal::apps {

void AddEvalCommand(CLI::App& root, Runner* run) {
  CLI::App* cmd = root.add_subcommand("eval", "not yet available in this build");
  cmd->allow_extras();
  cmd->callback([run] {
    *run = [] {
      std::cerr << "stereocal eval: not implemented in this build\n";
      return 1;
    };
  });
}

}  // namespace stereocal::apps
