#include "eval/report_demo.h"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "eval/compare.h"

extern char** environ;

namespace stereocal {

namespace fs = std::filesystem;

std::string ReportDir() {
  const char* env = std::getenv("STEREOCAL_REPORT_DIR");
  const std::string dir = env && *env ? env : std::string(STEREOCAL_SOURCE_DIR) + "/report";
  if (!fs::exists(dir + "/make_report.py"))
    throw RuntimeFailure(dir + "/make_report.py: not found (set STEREOCAL_REPORT_DIR to the report/ folder)");
  return dir;
}

int RunProcess(const std::vector<std::string>& argv, bool stdout_to_stderr) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (stdout_to_stderr) posix_spawn_file_actions_adddup2(&actions, 2, 1);
  pid_t pid;
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void ReportOptions::Check() const {
  if (eval_dir.empty()) throw InputError("report: --eval is required");
  if (out.empty()) throw InputError("report: --out is required");
}

void RunReport(const ReportOptions& o) {
  o.Check();
  if (!fs::is_directory(o.eval_dir)) throw FileError(o.eval_dir, "not a directory");
  if (!fs::exists(o.eval_dir + "/summary.json")) throw FileError(o.eval_dir + "/summary.json", "missing (run stereocal eval first)");
  if (fs::exists(o.out) && !o.force) throw FileError(o.out, "exists (use --force to overwrite)");
  const std::string script = ReportDir() + "/make_report.py";
  const int rc = RunProcess({STEREOCAL_PYTHON, script, "--eval", o.eval_dir, "--out", o.out});
  if (rc == 2) throw InputError(o.eval_dir + ": report input rejected (see the message above)");
  if (rc != 0) throw RuntimeFailure(script + " failed with exit code " + std::to_string(rc));
}

void DemoOptions::Check() const {
  if (out.empty()) throw InputError("demo: --out is required");
  if (onshore_frames < 0 || sea_frames < 0 || eval_frames < 0) throw InputError("demo: frame counts must be >= 0");
}

namespace {

std::string Fmt(const nlohmann::json& j, const char* unit, int prec = 3) {
  if (!j.is_number()) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << j.get<double>() << unit;
  return s.str();
}

const nlohmann::json& Get(const nlohmann::json& j, std::initializer_list<const char*> path) {
  static const nlohmann::json null_json;
  const nlohmann::json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return null_json;
    p = &(*p)[k];
  }
  return *p;
}

// One line per figure saying which of the self-calibrations `names` is closer to the truth:
// projection difference to truth per camera, rectification median |dy| and target depth bias per
// range bin against the true hull (both as distances to the truth calibration's own figure).
std::vector<std::string> CloserToTruth(const nlohmann::json& cals, const std::vector<std::string>& names) {
  std::vector<std::string> lines;
  if (!cals.contains("truth")) return lines;
  const nlohmann::json& truth = cals["truth"];
  auto compare = [&](const std::string& figure, const std::function<nlohmann::json(const nlohmann::json&)>& get) {
    std::vector<std::pair<double, std::string>> v;
    for (const std::string& n : names)
      if (cals.contains(n) && get(cals[n]).is_number()) v.emplace_back(get(cals[n]).get<double>(), n);
    if (v.size() < 2) return;
    std::sort(v.begin(), v.end());
    std::ostringstream s;
    s << "closer to truth, " << figure << ": " << v[0].second << " (";
    for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i].second << " " << std::setprecision(4) << v[i].first;
    s << ")";
    lines.push_back(s.str());
  };
  for (const char* side : {"left", "right"})
    compare(std::string("projection diff ") + side + " median [px]",
            [side](const nlohmann::json& c) { return Get(c, {"projection_diff_to_truth", side, "median_px"}); });
  const nlohmann::json& tdy = Get(truth, {"rectification", "median_abs_dy_px"});
  if (tdy.is_number())
    compare("rect. median |dy| minus the truth's [px]", [&](const nlohmann::json& c) {
      const nlohmann::json& d = Get(c, {"rectification", "median_abs_dy_px"});
      return d.is_number() ? nlohmann::json(std::abs(d.get<double>() - tdy.get<double>())) : nlohmann::json();
    });
  const nlohmann::json& tb = Get(truth, {"depth_vs_truth_target", "bins"});
  if (tb.is_array())
    for (const auto& b : tb) {
      if (b.value("count", 0) == 0 || !b["bias_m"].is_number()) continue;
      const double lo = b["range_min_m"].get<double>(), t = b["bias_m"].get<double>();
      std::ostringstream fig;
      fig << "depth bias vs true hull " << lo << "-" << b["range_max_m"].get<double>() << " m minus the truth's [m]";
      compare(fig.str(), [&](const nlohmann::json& c) {
        const nlohmann::json& cb = Get(c, {"depth_vs_truth_target", "bins"});
        if (cb.is_array())
          for (const auto& x : cb)
            if (x["range_min_m"].get<double>() == lo && x.value("count", 0) > 0 && x["bias_m"].is_number())
              return nlohmann::json(std::abs(x["bias_m"].get<double>() - t));
        return nlohmann::json();
      });
    }
  return lines;
}

}  // namespace

int RunDemo(const DemoOptions& o) {
  o.Check();
  PrepareOutputDir(o.out, o.force);
  const std::string exe = o.self_exe.empty() ? fs::read_symlink("/proc/self/exe").string() : o.self_exe;
  const std::string out = fs::absolute(o.out).string();
  // --force: the demo's own outputs are removed here, so the steps never need their --force.
  for (const char* part : {"onshore", "s2-facade", "reference", "selfcal", "epipolar", "eval", "report.html", "demo_steps.json"}) {
    std::error_code ec;
    fs::remove_all(out + "/" + part, ec);
  }
  const auto t0 = std::chrono::steady_clock::now();
  nlohmann::json steps = nlohmann::json::array();
  auto step = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), exe);
    std::cerr << "demo: [" << name << "]";
    for (size_t i = 1; i < args.size(); ++i) std::cerr << " " << args[i];
    std::cerr << "\n";
    const auto ts = std::chrono::steady_clock::now();
    const int rc = RunProcess(args);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
    steps.push_back({{"step", name}, {"exit_code", rc}, {"seconds", s}});
    std::cerr << "demo: [" << name << "] exit " << rc << " in " << std::fixed << std::setprecision(1) << s << " s\n";
    return rc;
  };
  auto frames = [](int n) { return n > 0 ? std::vector<std::string>{"--frames", std::to_string(n)} : std::vector<std::string>{}; };
  auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) { a.insert(a.end(), b.begin(), b.end()); return a; };
  auto finish = [&](int rc) {
    std::ofstream(out + "/demo_steps.json") << steps.dump(2) << "\n";
    return rc;
  };
  int rc;
  if ((rc = step("simulate onshore", with({"simulate", "--preset", "onshore", "--out", out + "/onshore"}, frames(o.onshore_frames)))) != 0) return finish(rc);
  if ((rc = step("simulate s2-facade", with({"simulate", "--preset", "s2-facade", "--out", out + "/s2-facade"}, frames(o.sea_frames)))) != 0) return finish(rc);
  if ((rc = step("calibrate", {"calibrate", "--session", out + "/onshore", "--out", out + "/reference"})) != 0) return finish(rc);
  const bool have_selfcal = step("selfcal", {"selfcal", "--session", out + "/s2-facade", "--init", out + "/reference", "--out", out + "/selfcal"}) == 0;
  if (!have_selfcal) std::cerr << "demo: selfcal failed; evaluating reference and truth only\n";
  // The navigation-free self-calibration on the same session, for comparison.
  const bool have_epipolar = step("selfcal epipolar", {"selfcal", "--method", "epipolar", "--session", out + "/s2-facade", "--init",
                                                       out + "/reference", "--out", out + "/epipolar"}) == 0;
  if (!have_epipolar) std::cerr << "demo: selfcal --method epipolar failed; not evaluated\n";
  std::vector<std::string> eval_args = {"eval", "--session", out + "/s2-facade", "--cal", "reference=" + out + "/reference"};
  if (have_selfcal) eval_args.insert(eval_args.end(), {"--cal", "selfcal=" + out + "/selfcal"});
  if (have_epipolar) eval_args.insert(eval_args.end(), {"--cal", "epipolar=" + out + "/epipolar"});
  eval_args.insert(eval_args.end(), {"--out", out + "/eval"});
  // eval exits 3 when a calibration fails its thresholds; at sea the onshore reference is expected
  // to (the sea rig's relative yaw differs from the onshore one), so the demo goes on.
  if ((rc = step("eval", with(eval_args, frames(o.eval_frames)))) != 0 && rc != 3) return finish(rc);
  if ((rc = step("report", {"report", "--eval", out + "/eval", "--out", out + "/report.html"})) != 0) return finish(rc);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::ifstream sf(out + "/eval/summary.json");
  nlohmann::json s = nlohmann::json::parse(sf, nullptr, false);
  std::cout << "report: " << out << "/report.html\n";
  std::cout << "demo time: " << std::fixed << std::setprecision(1) << total << " s\n";
  if (s.is_object() && s.contains("calibrations")) {
    for (const auto& [name, c] : s["calibrations"].items()) {
      std::cout << name << ": projection diff to truth (left median) "
                << Fmt(Get(c, {"projection_diff_to_truth", "left", "median_px"}), " px")
                << ", rectification median |dy| " << Fmt(Get(c, {"rectification", "median_abs_dy_px"}), " px")
                << ", bad-2 " << Fmt(Get(c, {"disparity", "bad2_pct"}), " %", 2)
                << ", depth frames " << Get(c, {"depth_vs_gnss", "frames"}).dump();
      const auto& bins = Get(c, {"depth_vs_gnss", "bins"});
      if (bins.is_array())
        for (const auto& b : bins)
          if (b.value("count", 0) > 0)
            std::cout << "; " << b["range_min_m"].get<double>() << "-" << b["range_max_m"].get<double>()
                      << " m bias vs GNSS " << Fmt(b["bias_m"], " m") << " (sigma_Z " << Fmt(b["sigma_z_m"], " m") << ", GNSS "
                      << Fmt(b["sigma_gnss_m"], " m") << ")";
      const auto& tb = Get(c, {"depth_vs_truth_target", "bins"});
      if (tb.is_array())
        for (const auto& b : tb)
          if (b.value("count", 0) > 0)
            std::cout << "; vs true hull " << b["range_min_m"].get<double>() << "-" << b["range_max_m"].get<double>()
                      << " m bias " << Fmt(b["bias_m"], " m");
      if (c.contains("accepted")) std::cout << (c["accepted"].get<bool>() ? "  [accepted]" : "  [not accepted]");
      std::cout << (c.value("pass", false) ? "  [pass]" : "  [FAIL]") << "\n";
    }
    for (const std::string& line : CloserToTruth(s["calibrations"], {"selfcal", "epipolar"})) std::cout << line << "\n";
  }
  std::cout << "expected: truth and selfcal pass their thresholds; the reference fails at sea (calibrated onshore, "
               "the sea rig differs by 0.05 deg relative yaw)\n";
  steps.push_back({{"step", "total"}, {"seconds", total}});
  return finish(0);
}

}  // namespace stereocal
