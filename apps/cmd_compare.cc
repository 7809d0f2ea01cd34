// stereocal compare --a CAL --b CAL --out DIR [--json] [--grid 60x50] [--focus-radius PX]
//                   [--image-size WxH] [--t-unit m|mm] [--force]
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/opencv_options.h"
#include "core/error.h"
#include "eval/compare.h"

namespace stereocal::apps {

namespace {

std::string FocusText(const nlohmann::json& side) {
  const nlohmann::json& r = side["focus_radius_px"];
  return r.is_number() ? "focus radius " + r.dump() + " px" : "focus: whole imager";
}

}  // namespace

void AddCompareCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<eval::CompareOptions>();
  auto grid = std::make_shared<std::string>("60");
  CLI::App* cmd = root.add_subcommand(
      "compare", "parameter table and projection difference (mrcal's method) of two calibrations");
  cmd->add_option("--a", o->a, "first calibration (CALDIR or any calibration file)")->required();
  cmd->add_option("--b", o->b, "second calibration")->required();
  cmd->add_option("--out", o->out, "output folder (CSV, PNG heat maps, compare.json)")->required();
  cmd->add_flag("--json", o->json, "print {left, right, parameters} as JSON on stdout");
  cmd->add_option("--grid", *grid,
                  "grid WIDTHxHEIGHT or WIDTH (height from the aspect ratio); default 60");
  // --radius: the option's earlier name, kept for existing scripts.
  cmd->add_option_function<double>(
      "--focus-radius,--radius", [o](const double& r) { o->diff.focus_radius_px = r; },
      "radius (px) around the imager centre over which the implied rotation is fitted; default "
      "min(W, H) / 6 as mrcal.projection_diff without uncertainties; 0 or negative: the whole "
      "imager");
  AddOpenCvReadOptions(cmd, &o->opencv);
  cmd->add_flag("--force", o->force, "overwrite a non-empty --out");
  cmd->callback([run, o, grid] {
    *run = [o, grid] {
      int w = 0, h = 0;
      char x = 0;
      const int n = std::sscanf(grid->c_str(), "%d%c%d", &w, &x, &h);
      if (n == 1)
        h = 0;
      else if (n != 3 || x != 'x')
        throw InputError("--grid '" + *grid + "': expected WIDTHxHEIGHT or WIDTH");
      o->diff.grid_width = w;
      o->diff.grid_height = h;
      const nlohmann::json j = eval::RunCompare(*o);
      if (o->json) {
        std::cout << j.dump(2) << "\n";
      } else {
        for (const char* side : {"left", "right"}) {
          if (j[side].is_null()) continue;
          std::cout << side << ": projection difference median " << j[side]["median_px"]
                    << " px, p95 " << j[side]["p95_px"] << " px, max " << j[side]["max_px"]
                    << " px (" << FocusText(j[side]) << ")\n";
        }
        std::cout << "written: " << o->out
                  << "/{parameters.csv,projection_diff_left.png,projection_diff_right.png,"
                     "compare.json}\n";
      }
      return 0;
    };
  });
}

}  // namespace stereocal::apps
