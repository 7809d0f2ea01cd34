#include "apps/calibration_report.h"

#include <filesystem>
#include <vector>

#include "apps/run_process.h"
#include "core/error.h"

namespace stereocal::apps {

namespace fs = std::filesystem;

namespace {

// make_calreport.py's exit codes besides 0 and 1.
constexpr int kScriptInputRejected = 2;
constexpr int kScriptVerdictFailed = 3;

std::string Script() { return ReportDir() + "/make_calreport.py"; }

void ThrowForExitCode(int rc, const CalibrationReportOptions& o) {
  if (rc == 0) return;
  if (rc == kScriptInputRejected)
    throw InputError(o.caldir + ": calibration report input rejected (see the message above)");
  if (rc == kScriptVerdictFailed)
    throw QualityFailure(o.caldir + ": the calibration fails the verdict of " + o.thresholds +
                         " (reasons above; " + ReportHtmlPath(o) + ")");
  throw RuntimeFailure(Script() + " failed with exit code " + std::to_string(rc));
}

}  // namespace

std::string ReportHtmlPath(const CalibrationReportOptions& o) {
  return o.out.empty() ? o.caldir + "/report.html" : o.out;
}

std::string ReportJsonPath(const CalibrationReportOptions& o) {
  return (fs::path(ReportHtmlPath(o)).parent_path() / "calibration_report.json").string();
}

void CheckCalibrationReportInputs(const CalibrationReportOptions& o) {
  if (!o.compare.empty() && !fs::exists(o.compare + "/left.cameramodel"))
    throw FileError(o.compare + "/left.cameramodel", "missing (--compare names a CALDIR)");
  if (o.thresholds.empty()) return;
  if (!fs::exists(o.thresholds)) throw FileError(o.thresholds, "missing (--thresholds)");
  const int rc = RunProcess({Python(), Script(), "--check-thresholds", o.thresholds});
  if (rc == kScriptInputRejected) throw FileError(o.thresholds, "rejected (see the message above)");
  if (rc != 0) throw RuntimeFailure(Script() + " failed with exit code " + std::to_string(rc));
}

void MakeCalibrationReport(const CalibrationReportOptions& o) {
  if (!fs::is_directory(o.caldir)) throw FileError(o.caldir, "not a folder");
  if (!fs::is_directory(o.session)) throw FileError(o.session, "session folder missing");
  for (const std::string& path : {ReportHtmlPath(o), ReportJsonPath(o)}) {
    if (fs::exists(path) && !o.force) throw OverwriteRefused(path);
  }
  std::vector<std::string> argv = {Python(),    Script(),         "--cal", o.caldir,
                                   "--session", o.session,        "--out", ReportHtmlPath(o),
                                   "--json",    ReportJsonPath(o)};
  if (!o.thresholds.empty()) argv.insert(argv.end(), {"--thresholds", o.thresholds});
  if (!o.compare.empty()) argv.insert(argv.end(), {"--compare", o.compare});
  if (o.quiet) argv.push_back("--quiet");
  // stdout stays the caller's (calibrate --json prints JSON there).
  ThrowForExitCode(RunProcess(argv, /*stdout_to_stderr=*/true), o);
}

}  // namespace stereocal::apps
