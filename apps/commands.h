// Subcommands of the stereocal CLI. Each AddXCommand registers its options on `root` and sets
// `*run` (through the subcommand's callback) to the function that does the work; that function
// returns the exit code. The CLI holds no logic: each command parses, calls a module, reports.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>

namespace stereocal::apps {

using Runner = std::function<int()>;

// Registers the subcommand `name`: `add_options(cmd, &options)` declares its options, which fill
// one Options object; when the subcommand is given, `*run` becomes `work(options)`. The object is
// shared because both the parser and the run outlive this call.
template <typename Options, typename AddOptions, typename Work>
CLI::App* AddCommand(CLI::App& root, Runner* run, const std::string& name, const std::string& help,
                     AddOptions add_options, Work work) {
  auto options = std::make_shared<Options>();
  CLI::App* cmd = root.add_subcommand(name, help);
  add_options(cmd, options.get());
  cmd->callback([run, options, work] { *run = [options, work] { return work(*options); }; });
  return cmd;
}

void AddConvertCommand(CLI::App& root, Runner* run);
void AddInspectCommand(CLI::App& root, Runner* run);
void AddSimulateCommand(CLI::App& root, Runner* run);
void AddPerturbCommand(CLI::App& root, Runner* run);
void AddCalibrateCommand(CLI::App& root, Runner* run);
void AddSelfcalCommand(CLI::App& root, Runner* run);
void AddCompareCommand(CLI::App& root, Runner* run);
void AddEvalCommand(CLI::App& root, Runner* run);
void AddReportCommand(CLI::App& root, Runner* run);
void AddDemoCommand(CLI::App& root, Runner* run);
void AddRegressCommand(CLI::App& root, Runner* run);
void AddBagCommands(CLI::App& root, Runner* run);  // import-bag, export-bag
void AddImportKittiCommand(CLI::App& root, Runner* run);
void AddNightlyCommand(CLI::App& root, Runner* run);

}  // namespace stereocal::apps
