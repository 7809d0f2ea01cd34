// `stereocal report` (runs report/make_report.py under Debian's python3) and `stereocal demo`
// (the whole chain: simulate, calibrate, selfcal, eval, report).
#pragma once

#include <string>
#include <vector>

namespace stereocal {

// The report/ folder: env STEREOCAL_REPORT_DIR, else the source tree's report/ (compile-time
// STEREOCAL_SOURCE_DIR). Throws RuntimeFailure when make_report.py is not there.
std::string ReportDir();

struct ReportOptions {
  std::string eval_dir;
  std::string out;   // report.html
  bool force = false;
  void Check() const;
};

// InputError (exit 2) when EVAL_DIR has no summary.json or OUT exists without --force;
// RuntimeFailure when the Python script fails.
void RunReport(const ReportOptions& options);

// Runs argv[0] with arguments and waits; returns the exit status (-1 when it could not start or
// was killed). stdout/stderr are inherited; stdout_to_stderr sends the child's stdout to our stderr
// (for a caller whose own stdout must stay machine-readable, e.g. `--json`).
int RunProcess(const std::vector<std::string>& argv, bool stdout_to_stderr = false);

struct DemoOptions {
  std::string out;
  bool force = false;
  int onshore_frames = 0;   // 0: preset default
  int sea_frames = 0;       // s2-facade pairs (the first N; 0: all 147 of the preset)
  int eval_frames = 6;      // frames evaluated (SGBM + ground truth per frame and calibration)
  std::string self_exe;     // the stereocal binary; default /proc/self/exe
  void Check() const;
};

// Returns 0 on success; the exit code of the first failing step otherwise.
int RunDemo(const DemoOptions& options);

}  // namespace stereocal
