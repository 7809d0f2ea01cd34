// Child processes of the CLI (the library modules never start one): `stereocal report` runs
// report/make_report.py, `demo` runs the stereocal binary step by step, `nightly` runs Snakemake,
// `regress` renders and calibrates its cached inputs.
#pragma once

#include <string>
#include <vector>

namespace stereocal::apps {

// Runs argv[0] with arguments and waits; returns the exit status (-1 when it could not start or
// was killed). stdout/stderr are inherited; stdout_to_stderr sends the child's stdout to our stderr
// (for a caller whose own stdout must stay machine-readable, e.g. `--json`).
int RunProcess(const std::vector<std::string>& argv, bool stdout_to_stderr = false);

// This stereocal binary (/proc/self/exe), for commands that run their own steps as children.
std::string SelfExe();

// The report/ folder: env STEREOCAL_REPORT_DIR, else the source tree's report/ (compile-time
// STEREOCAL_SOURCE_DIR). Throws RuntimeFailure when make_report.py is not there.
std::string ReportDir();

// Debian's python3 with numpy, matplotlib, mrcal and jsonschema (compile-time STEREOCAL_PYTHON).
std::string Python();

}  // namespace stereocal::apps
