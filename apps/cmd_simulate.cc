// stereocal simulate --preset NAME | --scenario FILE --out SESSION [--seed N] [--frames N]
//                    [--force] [--threads N] [--realistic-errors]
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "apps/commands.h"
#include "core/error.h"
#include "sim/scenario.h"
#include "sim/simulator.h"

namespace stereocal::apps {

namespace {
struct SimulateArgs {
  std::string preset, scenario;
  sim::SimulateOptions options;
  bool quiet = false;
  bool realistic_errors = false;
};

std::string ExecutablePath() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.string();
}

void AddSimulateOptions(CLI::App* cmd, SimulateArgs* args) {
  auto* p = cmd->add_option("--preset", args->preset,
                            "preset name: scenarios/<NAME>.yaml (onshore, s1-apriltags, s2-facade, "
                            "traffic-approach, traffic-crossing, traffic-overtaken, joyride)");
  auto* s =
      cmd->add_option("--scenario", args->scenario, "scenario file (docs/scenario-format.md)");
  p->excludes(s);
  s->excludes(p);
  cmd->add_option("--out", args->options.out, "session folder to write")->required();
  cmd->add_option("--seed", args->options.seed, "random seed (same seed, same bytes)");
  cmd->add_option("--frames", args->options.frames, "render only the first N stereo pairs");
  cmd->add_option("--threads", args->options.threads, "worker threads (default: all cores)");
  cmd->add_flag("--force", args->options.force, "replace an existing session folder");
  cmd->add_flag("--quiet", args->quiet, "no progress output");
  cmd->add_flag("--realistic-errors", args->realistic_errors,
                "add the navigation, timing and image errors measured on a real drive (sea "
                "scenarios; docs/scenario-format.md \"Real-data errors\")");
  cmd->add_flag(
      "--plan", args->options.plan_only,
      "check the scenario only: poses and target visibility, nothing rendered or written");
}

int RunSimulate(SimulateArgs& args) {
  if (args.preset.empty() == args.scenario.empty())
    throw InputError("simulate: give exactly one of --preset NAME or --scenario FILE");
  const std::string path =
      args.scenario.empty() ? sim::FindPreset(args.preset, ExecutablePath()) : args.scenario;
  sim::Scenario scenario = sim::LoadScenario(path);
  if (args.realistic_errors) sim::ApplyRealisticErrors(&scenario);
  args.options.progress = !args.quiet;
  const sim::SimulateSummary r = sim::Simulate(scenario, args.options);
  std::cout << "simulate: " << (args.options.plan_only ? "planned " : "wrote ") << args.options.out
            << ": " << r.frames << " stereo pairs (" << scenario.name << ", seed "
            << args.options.seed << "), " << std::fixed << std::setprecision(2)
            << r.pairs_per_second << " pairs/s rendering, set-up " << r.setup_seconds << " s";
  if (scenario.kind == "sea" && !scenario.targets.empty())
    std::cout << "; target0 in view in " << r.target_frames_in_view << "/" << r.frames
              << " frames at " << std::setprecision(1) << r.target_min_range_m << "-"
              << r.target_max_range_m << " m";
  std::cout << "\n";
  return 0;
}

}  // namespace

void AddSimulateCommand(CLI::App& root, Runner* run) {
  AddCommand<SimulateArgs>(root, run, "simulate",
                           "render a simulated session (images, nav, targets, truth/)",
                           AddSimulateOptions, RunSimulate);
}

}  // namespace stereocal::apps
