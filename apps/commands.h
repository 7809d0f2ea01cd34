// Subcommands of the stereocal CLI. Each AddXCommand registers its options on `root` and sets
// `*run` (through the subcommand's callback) to the function that does the work; that function
// returns the exit code. The CLI holds no logic: each command parses, calls a module, reports.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace stereocal::apps {

using Runner = std::function<int()>;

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
