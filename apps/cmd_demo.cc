// stereocal demo --out DIR [--force]: simulate onshore + s2-facade, calibrate, selfcal, eval,
// report.
#include <memory>

#include "apps/commands.h"
#include "apps/demo.h"

namespace stereocal::apps {

void AddDemoCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = root.add_subcommand(
      "demo", "the whole chain on simulated data: simulate, calibrate, selfcal, eval, report");
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_flag("--force", o->force, "reuse a non-empty --out (its demo outputs are replaced)");
  cmd->add_option("--onshore-frames", o->onshore_frames,
                  "onshore stereo pairs to simulate (0: preset default)");
  cmd->add_option("--sea-frames", o->sea_frames,
                  "s2-facade stereo pairs to simulate (default 0: all 147 of the preset; fewer is "
                  "faster but a short session leaves a common focal bias)");
  cmd->add_option("--eval-frames", o->eval_frames, "stereo pairs evaluated (SGBM + ground truth)");
  cmd->callback([run, o] { *run = [o] { return RunDemo(*o); }; });
}

}  // namespace stereocal::apps
