// stereocal nightly --sessions DIR --reference CALDIR --out DIR [--jobs N] [--thresholds FILE]
//   [--night YYYY-MM-DD] [--profile NAME|DIR] [--config KEY=VALUE ...] [--dry-run] [--force]
#include "apps/commands.h"
#include "apps/nightly.h"

namespace stereocal::apps {

namespace {

void AddNightlyOptions(CLI::App* cmd, NightlyOptions* o) {
  cmd->add_option("--sessions", o->sessions, "folder of the day's session folders")->required();
  cmd->add_option("--reference", o->reference, "onshore reference CALDIR")->required();
  cmd->add_option("--out", o->out, "nightly output folder (nights/, history.jsonl, index.html)")
      ->required();
  cmd->add_option("--jobs", o->jobs,
                  "local run: cores (default: all); with --profile: parallel jobs");
  cmd->add_option("--thresholds", o->thresholds,
                  "alert thresholds (default workflows/nightly/thresholds.yaml)");
  cmd->add_option("--night", o->night, "the night, YYYY-MM-DD (default: today, UTC)");
  cmd->add_option("--profile", o->profile,
                  "Snakemake profile: slurm, kubernetes (workflows/profiles/NAME) or a folder");
  cmd->add_option("--config", o->config,
                  "KEY=VALUE workflow setting (workflows/nightly/config.yaml), repeatable");
  cmd->add_flag("--dry-run", o->dry_run, "list the jobs Snakemake would run; run nothing");
  cmd->add_flag("--force", o->force, "redo every step of the night; accept a non-empty --out");
}

}  // namespace

void AddNightlyCommand(CLI::App& root, Runner* run) {
  AddCommand<NightlyOptions>(
      root, run, "nightly",
      "self-calibrate, evaluate and report the day's sessions on Snakemake "
      "(workflows/nightly), then index, trends and alerts (docs/nightly.md). Exit 1: a session "
      "failed; 3: an alert",
      AddNightlyOptions, RunNightly);
}

}  // namespace stereocal::apps
