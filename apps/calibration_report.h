// The reference calibration's report (report/make_calreport.py): report.html and
// calibration_report.json in a CALDIR, made by `stereocal calibrate` after the solve and by
// `stereocal report --cal` for an existing CALDIR (docs/reference-calibration.md).
#pragma once

#include <string>

namespace stereocal::apps {

struct CalibrationReportOptions {
  std::string caldir;
  std::string session;
  std::string out;         // report.html; empty: CALDIR/report.html
  std::string thresholds;  // empty: report/calreport_thresholds.yaml, and no exit 3
  std::string compare;     // an earlier reference CALDIR, or empty
  bool force = false;      // overwrite an existing report.html / calibration_report.json
  bool quiet = false;      // the verdict's reasons on stderr only when they fail the command
};

// report.html's path and calibration_report.json's (next to it).
std::string ReportHtmlPath(const CalibrationReportOptions& o);
std::string ReportJsonPath(const CalibrationReportOptions& o);

// InputError when --thresholds or --compare cannot be used (run before a long solve).
void CheckCalibrationReportInputs(const CalibrationReportOptions& o);

// Runs the script: InputError (exit 2) on bad input or an existing output without force,
// QualityFailure (exit 3) when --thresholds is given and the verdict fails, RuntimeFailure
// otherwise when the script fails.
void MakeCalibrationReport(const CalibrationReportOptions& o);

}  // namespace stereocal::apps
