// stereocal report --eval DIR --out report.html [--force]: runs report/make_report.py (Debian's
// python3), which validates EVAL_DIR/summary.json against docs/schemas/summary.schema.json.
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/run_process.h"
#include "core/error.h"

namespace stereocal::apps {

namespace fs = std::filesystem;

namespace {

// make_report.py's exit code for a missing or invalid summary.json (an input error).
constexpr int kReportInputRejected = 2;

struct ReportOptions {
  std::string eval_dir;
  std::string out;  // report.html
  bool force = false;
};

// InputError (exit 2) when EVAL_DIR has no summary.json, the script rejects it, or OUT exists
// without --force; RuntimeFailure when the script fails otherwise.
void RunReport(const ReportOptions& o) {
  if (!fs::is_directory(o.eval_dir)) throw FileError(o.eval_dir, "not a directory");
  if (!fs::exists(o.eval_dir + "/summary.json"))
    throw FileError(o.eval_dir + "/summary.json", "missing (run stereocal eval first)");
  if (fs::exists(o.out) && !o.force) throw FileError(o.out, "exists (use --force to overwrite)");
  const std::string script = ReportDir() + "/make_report.py";
  const int rc = RunProcess({Python(), script, "--eval", o.eval_dir, "--out", o.out});
  if (rc == kReportInputRejected)
    throw InputError(o.eval_dir + ": report input rejected (see the message above)");
  if (rc != 0) throw RuntimeFailure(script + " failed with exit code " + std::to_string(rc));
}

}  // namespace

void AddReportCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = root.add_subcommand(
      "report", "self-contained HTML report from an eval folder (report/make_report.py)");
  cmd->add_option("--eval", o->eval_dir, "folder written by stereocal eval")->required();
  cmd->add_option("--out", o->out, "report.html to write")->required();
  cmd->add_flag("--force", o->force, "overwrite an existing --out");
  cmd->callback([run, o] {
    *run = [o] {
      RunReport(*o);
      std::cout << "report: " << o->out << "\n";
      return 0;
    };
  });
}

}  // namespace stereocal::apps
