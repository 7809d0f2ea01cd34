// stereocal eval --session SESSION --cal NAME=CALDIR [--cal ...] --out DIR [--frames N] [--force]
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/pair_tolerance.h"
#include "eval/evaluate.h"

namespace stereocal::apps {

void AddEvalCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<EvalOptions>();
  auto cals = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = root.add_subcommand("eval", "evaluate calibrations on a session: projection difference, rectification, disparity, depth vs GNSS");
  cmd->add_option("--session", o->session, "session folder")->required();
  cmd->add_option("--cal", *cals, "NAME=CALDIR (repeatable); `truth` is added when the session has truth/");
  cmd->add_option("--out", o->out, "output folder (summary.json, CSVs, PNGs)")->required();
  cmd->add_option("--frames", o->frames, "evaluate this many stereo pairs, evenly spaced (0: all)");
  cmd->add_option("--num-disparities", o->sgbm.num_disparities, "SGBM numDisparities (multiple of 16)");
  cmd->add_flag("--force", o->force, "overwrite a non-empty --out");
  AddPairToleranceOption(cmd, &o->pair_tolerance_ms);
  cmd->callback([run, o, cals] {
    *run = [o, cals] {
      for (const auto& c : *cals) o->calibrations.push_back(ParseNamedCal(c));
      const nlohmann::json s = RunEval(*o);
      for (const auto& [name, c] : s["calibrations"].items()) {
        std::cout << name << ": rectification median |dy| " << c["rectification"]["median_abs_dy_px"] << " px ("
                  << c["rectification"]["matches"] << " matches)";
        if (!c["disparity"].is_null()) std::cout << ", bad-2 " << c["disparity"]["bad2_pct"] << " %";
        std::cout << ", depth frames " << c["depth_vs_gnss"]["frames"] << (c["pass"].get<bool>() ? " [pass]" : " [FAIL]") << "\n";
      }
      if (s.contains("depth_note")) std::cout << "depth vs GNSS: " << s["depth_note"].get<std::string>() << "\n";
      std::cout << "written: " << o->out << "/summary.json\n";
      return 0;
    };
  });
}

}  // namespace stereocal::apps
