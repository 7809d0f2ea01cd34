// stereocal compare --a CALDIR --b CALDIR --out DIR [--json] [--grid 60x50] [--radius R] [--force]
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "core/error.h"
#include "eval/compare.h"

namespace stereocal::apps {

void AddCompareCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<CompareOptions>();
  auto grid = std::make_shared<std::string>("60");
  CLI::App* cmd = root.add_subcommand("compare", "parameter table and projection difference (mrcal's method) of two calibrations");
  cmd->add_option("--a", o->a, "first calibration (CALDIR or any calibration file)")->required();
  cmd->add_option("--b", o->b, "second calibration")->required();
  cmd->add_option("--out", o->out, "output folder (CSV, PNG heat maps, compare.json)")->required();
  cmd->add_flag("--json", o->json, "print {left, right, parameters} as JSON on stdout");
  cmd->add_option("--grid", *grid, "grid WIDTHxHEIGHT or WIDTH (height from the aspect ratio); default 60");
  cmd->add_option("--radius", o->diff.focus_radius, "focus radius (px) around the imager centre for the rotation fit; default: whole imager");
  cmd->add_flag("--force", o->force, "overwrite a non-empty --out");
  cmd->callback([run, o, grid] {
    *run = [o, grid] {
      int w = 0, h = 0;
      char x = 0;
      const int n = std::sscanf(grid->c_str(), "%d%c%d", &w, &x, &h);
      if (n == 1) h = 0;
      else if (n != 3 || x != 'x') throw InputError("--grid '" + *grid + "': expected WIDTHxHEIGHT or WIDTH");
      o->diff.grid_width = w;
      o->diff.grid_height = h;
      const nlohmann::json j = RunCompare(*o);
      if (o->json) {
        std::cout << j.dump(2) << "\n";
      } else {
        for (const char* side : {"left", "right"}) {
          if (j[side].is_null()) continue;
          std::cout << side << ": projection difference median " << j[side]["median_px"] << " px, p95 "
                    << j[side]["p95_px"] << " px, max " << j[side]["max_px"] << " px\n";
        }
        std::cout << "written: " << o->out << "/{parameters.csv,projection_diff_left.png,projection_diff_right.png,compare.json}\n";
      }
      return 0;
    };
  });
}

}  // namespace stereocal::apps
