// stereocal: command-line front end. Exit codes (docs/conventions.md): 0 ok, 1 runtime failure,
// 2 usage or input error, 3 quality threshold or regression failed.
#include <CLI/CLI.hpp>
#include <iostream>

#include "apps/commands.h"
#include "core/error.h"
#include "core/version.h"

// A function-try-block: setting up the commands may throw too (std::bad_alloc), and nothing may
// escape main without a message and an exit code.
int main(int argc, char** argv) try {
  using namespace stereocal;
  CLI::App app{
      "stereocal: stereo calibration (Zhang/mrcal/OpenCV) vs SRE self-calibration, "
      "evaluated on rectification, disparity and depth"};
  app.require_subcommand(1);
  app.set_version_flag("--version", SoftwareVersion() + " (" + SoftwareGit() + ")");
  apps::Runner run;
  apps::AddConvertCommand(app, &run);
  apps::AddInspectCommand(app, &run);
  apps::AddSimulateCommand(app, &run);
  apps::AddPerturbCommand(app, &run);
  apps::AddCalibrateCommand(app, &run);
  apps::AddSelfcalCommand(app, &run);
  apps::AddCompareCommand(app, &run);
  apps::AddEvalCommand(app, &run);
  apps::AddReportCommand(app, &run);
  apps::AddDemoCommand(app, &run);
  apps::AddRegressCommand(app, &run);
  apps::AddBagCommands(app, &run);
  apps::AddImportKittiCommand(app, &run);
  apps::AddNightlyCommand(app, &run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    return run ? run() : 2;
  } catch (const InputError& e) {
    std::cerr << "stereocal: error: " << e.what() << "\n";
    return 2;
  } catch (const QualityFailure& e) {
    std::cerr << "stereocal: quality check failed: " << e.what() << "\n";
    return 3;
  } catch (const RuntimeFailure& e) {
    std::cerr << "stereocal: failed: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "stereocal: internal error: " << e.what() << "\n";
    return 1;
  }
} catch (const std::exception& e) {
  std::cerr << "stereocal: internal error: " << e.what() << "\n";
  return 1;
} catch (...) {
  std::cerr << "stereocal: internal error\n";
  return 1;
}
