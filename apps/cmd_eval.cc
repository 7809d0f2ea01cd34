// stereocal eval --session SESSION --cal NAME=CALDIR [--cal ...] --out DIR [--frames N] [--force]
//               [--thresholds FILE]   exit 3 when a calibration fails its thresholds
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/pair_tolerance.h"
#include "apps/run_process.h"
#include "core/error.h"
#include "eval/evaluate.h"

namespace stereocal::apps {

namespace {

// As summary.json writes it: a number, or null when undefined.
std::string JsonNumber(double v) { return nlohmann::json(v).dump(); }

void PrintLidar(const eval::LidarSection& l) {
  std::cout << ", LiDAR " << l.points << " points";
  if (l.disparity) std::cout << " D1 " << JsonNumber(l.disparity->all.d1_pct) << " %";
  if (l.fit.ok)
    std::cout << " depth-scale error " << JsonNumber(l.fit.depth_scale_error_pct) << " % yaw error "
              << JsonNumber(l.fit.yaw_error_deg) << " deg";
}

void PrintSummary(const eval::Summary& s, const std::string& out) {
  for (const auto& [name, c] : s.calibrations) {
    std::cout << name << ": rectification median |dy| "
              << JsonNumber(c.rectification.median_abs_dy_px) << " px (" << c.rectification.matches
              << " matches)";
    if (c.disparity) std::cout << ", bad-2 " << JsonNumber(c.disparity->all.bad2_pct) << " %";
    std::cout << ", depth frames " << c.depth_vs_gnss.frames;
    if (c.depth_vs_lidar) PrintLidar(*c.depth_vs_lidar);
    std::cout << (c.pass ? " [pass]" : " [FAIL]") << "\n";
  }
  if (!s.depth_note.empty()) std::cout << "depth vs GNSS: " << s.depth_note << "\n";
  std::cout << "written: " << out << "/summary.json\n";
}

// The depth cost of keeping the reference (summary.json "health") has one home, report/health.py,
// which the nightly records and the reports use too; it rewrites summary.json atomically.
void AddHealth(const std::string& out) {
  const std::string script = ReportDir() + "/health.py";
  const int rc = RunProcess({Python(), script, "summary", out + "/summary.json"});
  if (rc != 0) throw RuntimeFailure(script + " failed with exit code " + std::to_string(rc));
}

}  // namespace

void AddEvalCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<eval::EvalOptions>();
  auto cals = std::make_shared<std::vector<std::string>>();
  auto thresholds = std::make_shared<std::string>();
  CLI::App* cmd = root.add_subcommand(
      "eval",
      "evaluate calibrations on a session: projection difference, rectification, disparity, "
      "depth vs GNSS, depth vs LiDAR (sessions with lidar0/)");
  cmd->add_option("--session", o->session, "session folder")->required();
  cmd->add_option("--cal", *cals,
                  "NAME=CALDIR (repeatable); `truth` is added when the session has truth/");
  cmd->add_option("--out", o->out, "output folder (summary.json, CSVs, PNGs)")->required();
  cmd->add_option("--frames", o->frames, "evaluate this many stereo pairs, evenly spaced (0: all)");
  cmd->add_option("--num-disparities", o->sgbm.num_disparities,
                  "SGBM numDisparities (multiple of 16)");
  cmd->add_flag("--force", o->force, "overwrite a non-empty --out");
  cmd->add_option("--thresholds", *thresholds,
                  "YAML thresholds (rect_median_abs_dy_px 0.05, depth_abs_error_sigmas 2, "
                  "depth_bias_sigmas 1 by default); exit 3 when a calibration fails them");
  AddPairToleranceOption(cmd, &o->pair_tolerance_ms);
  cmd->callback([run, o, cals, thresholds] {
    *run = [o, cals, thresholds] {
      for (const auto& c : *cals) o->calibrations.push_back(eval::ParseNamedCal(c));
      if (!thresholds->empty()) o->thresholds = eval::LoadEvalThresholds(*thresholds);
      const eval::Summary s = eval::RunEval(*o);
      AddHealth(o->out);
      PrintSummary(s, o->out);
      const std::string failures = eval::EvalFailures(s);
      if (!failures.empty())
        throw QualityFailure("eval: thresholds failed (summary.json written):\n" + failures);
      return 0;
    };
  });
}

}  // namespace stereocal::apps
