// stereocal inspect (placeholder).
#include <iostream>

#include "apps/commands.h"

namespace stereocal::apps {

void AddInspectCommand(CLI::App& root, Runner* run) {
  CLI::App* cmd = root.add_subcommand("inspect", "not yet available in this build");
  cmd->allow_extras();
  cmd->callback([run] {
    *run = [] {
      std::cerr << "stereocal inspect: not implemented in this build\n";
      return 1;
    };
  });
}

}  // namespace stereocal::apps
