// stereocal demo --out DIR [--force]: simulate onshore + s2-facade, calibrate, selfcal, eval,
// report.
#include "apps/commands.h"
#include "apps/demo.h"

namespace stereocal::apps {

namespace {

void AddDemoOptions(CLI::App* cmd, DemoOptions* o) {
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_flag("--force", o->force, "reuse a non-empty --out (its demo outputs are replaced)");
  cmd->add_option("--onshore-frames", o->onshore_frames,
                  "onshore stereo pairs to simulate (0: preset default)");
  cmd->add_option("--sea-frames", o->sea_frames,
                  "s2-facade stereo pairs to simulate (default 0: all 147 of the preset; fewer is "
                  "faster but a short session leaves a common focal bias)");
  cmd->add_option("--eval-frames", o->eval_frames, "stereo pairs evaluated (SGBM + ground truth)");
}

}  // namespace

void AddDemoCommand(CLI::App& root, Runner* run) {
  AddCommand<DemoOptions>(
      root, run, "demo",
      "the whole chain on simulated data: simulate, calibrate, selfcal, eval, report",
      AddDemoOptions, RunDemo);
}

}  // namespace stereocal::apps
