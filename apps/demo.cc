#include "apps/demo.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "apps/run_process.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/timer.h"
#include "eval/compare.h"
#include "eval/summary.h"

namespace stereocal::apps {

namespace fs = std::filesystem;

void DemoOptions::Check() const {
  if (out.empty()) throw InputError("demo: --out is required");
  if (onshore_frames < 0 || sea_frames < 0 || eval_frames < 0)
    throw InputError("demo: frame counts must be >= 0");
}

namespace {

// eval's exit code when a calibration fails its thresholds: at sea the onshore reference is
// expected to (the sea rig's relative yaw differs from the onshore one), so the demo goes on.
constexpr int kEvalThresholdsFailed = 3;
// Digits of the closer-to-truth figures.
constexpr int kComparisonDigits = 4;

std::string Fmt(double v, const char* unit, int prec = 3) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v << unit;
  return s.str();
}

// The demo's steps, each `stereocal ARGS` run as a child and logged in demo_steps.json.
class StepRunner {
 public:
  StepRunner(std::string exe, std::string out) : exe_(std::move(exe)), out_(std::move(out)) {}

  int Run(const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), exe_);
    std::cerr << "demo: [" << name << "]";
    for (size_t i = 1; i < args.size(); ++i) std::cerr << " " << args[i];
    std::cerr << "\n";
    const Stopwatch watch;
    const int rc = RunProcess(args);
    const double s = watch.Seconds();
    steps_.push_back({{"step", name}, {"exit_code", rc}, {"seconds", s}});
    std::cerr << "demo: [" << name << "] exit " << rc << " in " << std::fixed
              << std::setprecision(1) << s << " s\n";
    return rc;
  }
  void AddTotal(double seconds) { steps_.push_back({{"step", "total"}, {"seconds", seconds}}); }
  // Writes demo_steps.json and passes the exit code on.
  int Finish(int rc) const {
    WriteFileAtomic(out_ + "/demo_steps.json", steps_.dump(2) + "\n");
    return rc;
  }

 private:
  std::string exe_, out_;
  nlohmann::json steps_ = nlohmann::json::array();
};

std::vector<std::string> With(std::vector<std::string> a, int frames) {
  if (frames > 0) a.insert(a.end(), {"--frames", std::to_string(frames)});
  return a;
}

// simulate -> calibrate -> selfcal (both methods) -> eval -> report; returns the first failing
// step's exit code (selfcal failures only drop that calibration from the evaluation).
int RunSteps(const DemoOptions& o, const std::string& out, StepRunner* step) {
  int rc = step->Run(
      "simulate onshore",
      With({"simulate", "--preset", "onshore", "--out", out + "/onshore"}, o.onshore_frames));
  if (rc != 0) return rc;
  rc = step->Run(
      "simulate s2-facade",
      With({"simulate", "--preset", "s2-facade", "--out", out + "/s2-facade"}, o.sea_frames));
  if (rc != 0) return rc;
  rc = step->Run("calibrate",
                 {"calibrate", "--session", out + "/onshore", "--out", out + "/reference"});
  if (rc != 0) return rc;
  const bool have_selfcal =
      step->Run("selfcal", {"selfcal", "--session", out + "/s2-facade", "--init",
                            out + "/reference", "--out", out + "/selfcal"}) == 0;
  if (!have_selfcal) std::cerr << "demo: selfcal failed; evaluating reference and truth only\n";
  // The navigation-free self-calibration on the same session, for comparison.
  const bool have_epipolar =
      step->Run("selfcal epipolar",
                {"selfcal", "--method", "epipolar", "--session", out + "/s2-facade", "--init",
                 out + "/reference", "--out", out + "/epipolar"}) == 0;
  if (!have_epipolar) std::cerr << "demo: selfcal --method epipolar failed; not evaluated\n";
  std::vector<std::string> eval_args = {"eval", "--session", out + "/s2-facade", "--cal",
                                        "reference=" + out + "/reference"};
  if (have_selfcal) eval_args.insert(eval_args.end(), {"--cal", "selfcal=" + out + "/selfcal"});
  if (have_epipolar) eval_args.insert(eval_args.end(), {"--cal", "epipolar=" + out + "/epipolar"});
  eval_args.insert(eval_args.end(), {"--out", out + "/eval"});
  rc = step->Run("eval", With(eval_args, o.eval_frames));
  if (rc != 0 && rc != kEvalThresholdsFailed) return rc;
  return step->Run("report", {"report", "--eval", out + "/eval", "--out", out + "/report.html"});
}

void PrintCalibration(const std::string& name, const eval::CalibrationSummary& c) {
  const double left_diff =
      c.projection_diff_to_truth ? c.projection_diff_to_truth->left.median_px : std::nan("");
  std::cout << name << ": projection diff to truth (left median) " << Fmt(left_diff, " px")
            << ", rectification median |dy| " << Fmt(c.rectification.median_abs_dy_px, " px")
            << ", bad-2 " << Fmt(c.disparity ? c.disparity->all.bad2_pct : std::nan(""), " %", 2)
            << ", depth frames " << c.depth_vs_gnss.frames;
  for (const auto& b : c.depth_vs_gnss.bins)
    if (b.bin.count > 0)
      std::cout << "; " << b.bin.range_min_m << "-" << b.bin.range_max_m << " m bias vs GNSS "
                << Fmt(b.bin.bias_m, " m") << " (sigma_Z " << Fmt(b.bin.sigma_z_m, " m")
                << ", GNSS " << Fmt(b.bin.sigma_gnss_m, " m") << ")";
  if (c.depth_vs_truth_target)
    for (const auto& b : c.depth_vs_truth_target->bins)
      if (b.bin.count > 0)
        std::cout << "; vs true hull " << b.bin.range_min_m << "-" << b.bin.range_max_m
                  << " m bias " << Fmt(b.bin.bias_m, " m");
  if (c.accepted) std::cout << (*c.accepted ? "  [accepted]" : "  [not accepted]");
  std::cout << (c.pass ? "  [pass]" : "  [FAIL]") << "\n";
}

void PrintResults(const std::string& out, double total_s) {
  std::cout << "report: " << out << "/report.html\n";
  std::cout << "demo time: " << std::fixed << std::setprecision(1) << total_s << " s\n";
  // The stream stays fixed with one decimal, as the range bins have always been printed.
  try {
    const eval::Summary s = eval::ReadSummary(out + "/eval/summary.json");
    for (const auto& [name, c] : s.calibrations) PrintCalibration(name, c);
    for (const eval::CloserToTruth& c : s.closer_to_truth) {
      std::cout << "closer to truth, " << c.figure << ": " << c.closer << " (";
      const char* sep = "";
      for (const auto& [name, d] : c.distance_to_truth) {
        std::cout << sep << name << " " << std::setprecision(kComparisonDigits) << d;
        sep = ", ";
      }
      std::cout << ")\n";
    }
  } catch (const InputError& e) {
    std::cerr << "demo: no figures: " << e.what() << "\n";
  }
  std::cout << "expected: truth and selfcal pass their thresholds; the reference fails at sea "
               "(calibrated onshore, the sea rig differs by 0.05 deg relative yaw)\n";
}

}  // namespace

int RunDemo(const DemoOptions& o) {
  o.Check();
  eval::PrepareOutputDir(o.out, o.force);
  const std::string exe = o.self_exe.empty() ? SelfExe() : o.self_exe;
  const std::string out = fs::absolute(o.out).string();
  // --force: the demo's own outputs are removed here, so the steps never need their --force.
  for (const char* part : {"onshore", "s2-facade", "reference", "selfcal", "epipolar", "eval",
                           "report.html", "demo_steps.json"}) {
    std::error_code ec;
    fs::remove_all(out + "/" + part, ec);
  }
  const Stopwatch watch;
  StepRunner step(exe, out);
  const int rc = RunSteps(o, out, &step);
  if (rc != 0) return step.Finish(rc);
  const double total_s = watch.Seconds();
  PrintResults(out, total_s);
  step.AddTotal(total_s);
  return step.Finish(0);
}

}  // namespace stereocal::apps
