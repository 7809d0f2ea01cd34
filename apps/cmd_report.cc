// stereocal report --eval DIR --out report.html [--force]: runs report/make_report.py (Debian's
// python3), which validates EVAL_DIR/summary.json against docs/schemas/summary.schema.json.
// stereocal report --cal CALDIR --session S [--out FILE] [--thresholds FILE] [--compare CALDIR]:
// the reference calibration's report (apps/calibration_report.h, report/make_calreport.py).
#include <filesystem>
#include <iostream>

#include "apps/calibration_report.h"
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
  CalibrationReportOptions cal;  // --cal: the reference calibration's report
};

// InputError (exit 2) when EVAL_DIR has no summary.json, the script rejects it, or OUT exists
// without --force; RuntimeFailure when the script fails otherwise.
void RunEvaluationReport(const std::string& eval_dir, const std::string& out, bool force) {
  if (!fs::is_directory(eval_dir)) throw FileError(eval_dir, "not a directory");
  if (!fs::exists(eval_dir + "/summary.json"))
    throw FileError(eval_dir + "/summary.json", "missing (run stereocal eval first)");
  if (out.empty()) throw InputError("report --eval: --out is required");
  if (fs::exists(out) && !force) throw OverwriteRefused(out);
  const std::string script = ReportDir() + "/make_report.py";
  const int rc = RunProcess({Python(), script, "--eval", eval_dir, "--out", out});
  if (rc == kReportInputRejected)
    throw InputError(eval_dir + ": report input rejected (see the message above)");
  if (rc != 0) throw RuntimeFailure(script + " failed with exit code " + std::to_string(rc));
}

// The path written, after the report of --eval or of --cal.
std::string RunReport(const ReportOptions& o) {
  if (o.eval_dir.empty() == o.cal.caldir.empty())
    throw InputError("report: give either --eval DIR or --cal CALDIR --session S");
  if (!o.eval_dir.empty()) {
    RunEvaluationReport(o.eval_dir, o.cal.out, o.cal.force);
    return o.cal.out;
  }
  if (o.cal.session.empty()) throw InputError("report --cal: --session is required");
  CheckCalibrationReportInputs(o.cal);
  MakeCalibrationReport(o.cal);
  return ReportHtmlPath(o.cal);
}

void AddReportOptions(CLI::App* cmd, ReportOptions* o) {
  cmd->add_option("--eval", o->eval_dir, "folder written by stereocal eval");
  cmd->add_option("--cal", o->cal.caldir, "reference CALDIR written by stereocal calibrate");
  cmd->add_option("--session", o->cal.session, "--cal: the board session it was calibrated on");
  cmd->add_option("--out", o->cal.out,
                  "report.html to write (--eval: required; --cal: default CALDIR/report.html, "
                  "calibration_report.json beside it)");
  cmd->add_option("--thresholds", o->cal.thresholds,
                  "--cal: the verdict's thresholds (YAML); exit 3 when the verdict fails");
  cmd->add_option("--compare", o->cal.compare,
                  "--cal: an earlier reference CALDIR (projection difference to it)");
  cmd->add_flag("--force", o->cal.force, "overwrite an existing report");
}

int PrintReport(const ReportOptions& o) {
  std::cout << "report: " << RunReport(o) << "\n";
  return 0;
}

}  // namespace

void AddReportCommand(CLI::App& root, Runner* run) {
  AddCommand<ReportOptions>(
      root, run, "report",
      "self-contained HTML report of an eval folder (report/make_report.py) or of a reference "
      "CALDIR (report/make_calreport.py)",
      AddReportOptions, PrintReport);
}

}  // namespace stereocal::apps
