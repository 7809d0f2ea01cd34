// `stereocal nightly`: validates a night's inputs and runs the Snakemake workflow
// workflows/nightly/Snakefile on them (docs/nightly.md); the exit code sums the night up. In the
// CLI rather than a library module: it starts processes (make_index.py, Snakemake).
#pragma once

#include <string>
#include <vector>

namespace stereocal::apps {

struct NightlyOptions {
  std::string sessions;    // folder of the day's session folders
  std::string reference;   // onshore reference CALDIR
  std::string out;         // nightly output folder (accumulates nights)
  int jobs = 0;            // 0: local run on every core; with a profile: the profile's `jobs`
  std::string thresholds;  // empty: workflows/nightly/thresholds.yaml
  std::string night;       // YYYY-MM-DD; empty: today (UTC)
  std::string profile;     // empty: local run; NAME (workflows/profiles/NAME) or a folder
  bool dry_run = false;
  bool force = false;
  std::vector<std::string> config;  // KEY=VALUE workflow settings (workflows/nightly/config.yaml)
  std::string self_exe;             // the stereocal binary; default /proc/self/exe
  void Check() const;
};

// workflows/: env STEREOCAL_WORKFLOW_DIR, else the source tree's workflows/.
std::string WorkflowDir();

// The workflow venv's snakemake: env STEREOCAL_SNAKEMAKE, else <source>/.venv-workflow/bin/.
std::string SnakemakePath();

// Throws InputError (exit 2) naming the path for bad inputs or a missing workflow venv. Returns
// 0 (all sessions ok, no alert), 1 (a session or the workflow failed), 3 (an alert).
int RunNightly(const NightlyOptions& options);

}  // namespace stereocal::apps
