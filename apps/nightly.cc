#include "apps/nightly.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "apps/run_process.h"
#include "core/atomic_file.h"
#include "core/calibration_io.h"
#include "core/error.h"
#include "core/yaml_reader.h"

namespace stereocal::apps {

namespace fs = std::filesystem;

namespace {

// Settings the command derives from its own options; --config may not set them.
const char* const kOwnKeys[] = {"sessions_dir", "sessions", "reference",  "night",
                                "stereocal",    "python",   "report_dir", "thresholds"};

std::string TodayUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

bool ValidNight(const std::string& s) {
  static const std::regex re(R"(^(\d{4})-(\d{2})-(\d{2})$)");
  std::smatch m;
  if (!std::regex_match(s, m, re)) return false;
  const int y = std::stoi(m[1]), mo = std::stoi(m[2]), d = std::stoi(m[3]);
  static const int days[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (mo < 1 || mo > 12 || d < 1 || d > days[mo - 1]) return false;
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return !(mo == 2 && d == 29 && !leap);
}

// The Snakefile checks `method` too, but only after Snakemake started; a typo must stop the
// night before anything is written.
void CheckMethod(const std::string& method) {
  for (const char* m : {"auto", "sre", "epipolar", "both"})
    if (method == m) return;
  throw InputError("--config method=" + method + ": expected auto, sre, epipolar or both");
}

bool IsBagFile(const fs::path& p) { return p.extension() == ".bag" || p.extension() == ".mcap"; }

// What the workflow imports or runs (the Snakefile's `recording()` decides the kind; this only
// needs to know that the day holds at least one): a session folder, a folder with a bag mapping
// or a ROS2 bag, a KITTI raw drive.
bool IsRecordingFolder(const fs::path& p) {
  for (const char* f : {"session.yaml", "mapping.yaml", "metadata.yaml"})
    if (fs::is_regular_file(p / f)) return true;
  return fs::is_directory(p / "oxts") || fs::is_directory(p / "image_00");
}

// Non-hidden subfolders and bag files (NAME.bag, NAME.mcap: session NAME) of DIR, sorted. At
// least one must be a session or a raw recording (docs/nightly.md "Inputs").
std::vector<std::string> ListSessions(const std::string& dir) {
  if (!fs::exists(dir)) throw FileError(dir, "does not exist");
  if (!fs::is_directory(dir))
    throw FileError(dir, "is not a folder (expected a folder of sessions)");
  std::vector<std::string> names;
  bool any_session = false;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (e.is_directory()) {
      names.push_back(name);
      any_session = any_session || IsRecordingFolder(e.path());
    } else if (IsBagFile(e.path())) {
      names.push_back(e.path().stem().string());
      any_session = true;
    }
  }
  if (ec) throw FileError(dir, "cannot list: " + ec.message());
  if (names.empty()) throw FileError(dir, "is empty (no session folders)");
  if (!any_session)
    throw FileError(dir,
                    "is not a folder of sessions (no subfolder has a session.yaml, and there is no "
                    "ROS bag or KITTI drive)");
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

void CheckReference(const std::string& dir) {
  if (!fs::is_directory(dir)) throw FileError(dir, "reference CALDIR is not a folder");
  for (const char* f : {"left.cameramodel", "right.cameramodel"})
    if (!fs::exists(fs::path(dir) / f))
      throw FileError((fs::path(dir) / f).string(),
                      "missing (the reference must be a stereo CALDIR)");
  if (!ReadCalDir(dir).has_right) throw FileError(dir, "reference is not a stereo calibration");
}

// True when OUT holds something besides the given inputs (a storage layout keeps them inside).
bool HoldsOtherFiles(const std::string& out, const std::vector<std::string>& inputs) {
  std::vector<std::string> tops;
  for (const auto& p : inputs) {
    const fs::path rel =
        fs::absolute(p).lexically_normal().lexically_relative(fs::absolute(out).lexically_normal());
    if (!rel.empty() && *rel.begin() != "..") tops.push_back(rel.begin()->string());
  }
  for (const auto& e : fs::directory_iterator(out))
    if (std::find(tops.begin(), tops.end(), e.path().filename().string()) == tops.end())
      return true;
  return false;
}

// OUT accumulates nights; a folder holding other files that is not a nightly output is refused
// without --force, and OUT must be writable before hours of work start.
void PrepareOut(const std::string& out, const std::vector<std::string>& inputs, bool force) {
  const fs::path marker = fs::path(out) / "nightly.json";
  if (fs::exists(out)) {
    if (!fs::is_directory(out)) throw FileError(out, "exists and is not a folder");
    if (!fs::exists(marker) && !force && HoldsOtherFiles(out, inputs))
      throw FileError(
          out,
          "exists, is not empty and is not a nightly output folder (no nightly.json); use --force");
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw FileError(out, "cannot create: " + ec.message());
  const fs::path probe = fs::path(out) / (".write-test-" + std::to_string(getpid()));
  {
    std::ofstream f(probe);
    f << "x";
    if (!f) throw FileError(out, "is not writable");
  }
  fs::remove(probe, ec);
  if (!fs::exists(marker))
    WriteFileAtomic(marker.string(),
                    nlohmann::json{{"format", "stereocal-nightly/1"}}.dump() + "\n");
}

std::string ResolveProfile(const std::string& p) {
  const fs::path named = fs::path(WorkflowDir()) / "profiles" / p;
  const bool is_name = p.find('/') == std::string::npos && fs::exists(named / "config.yaml");
  const fs::path dir = is_name ? named : fs::path(p);
  if (!fs::exists(dir / "config.yaml"))
    throw FileError(p, "not a Snakemake profile (neither workflows/profiles/" + p +
                           "/config.yaml nor " + (dir / "config.yaml").string() + " exists)");
  return fs::absolute(dir).string();
}

// A profile with a default storage provider (the Kubernetes one) makes Snakemake ask the bucket
// even in a dry run; the offline dry run plans against the local OUT instead. The profile is
// Snakemake's file (any of its options may be there), so only this key is read, not all checked.
bool ProfileUsesStorage(const std::string& dir) {
  const YamlNode config = LoadYamlFile(dir + "/config.yaml");
  if (!config.raw().IsMap()) config.Fail("expected a map of Snakemake options");
  return config.Has("default-storage-provider") &&
         config["default-storage-provider"].String() != "none";
}

nlohmann::json ParseConfigValue(const std::string& v) {
  const nlohmann::json j = nlohmann::json::parse(v, nullptr, false);
  return j.is_discarded() ? nlohmann::json(v) : j;
}

// Reads OUT/nights/NIGHT/night.json (written by the index rule) and prints the night's result.
int Summarize(const std::string& night_json, int snakemake_rc) {
  std::ifstream f(night_json);
  const nlohmann::json n = nlohmann::json::parse(f, nullptr, false);
  if (!f.is_open() || n.is_discarded() || !n.contains("sessions")) {
    std::cerr << "nightly: snakemake exited with " << snakemake_rc << " and " << night_json
              << " was not written (see the Snakemake log above)\n";
    return 1;
  }
  int failed = 0;
  for (const auto& s : n["sessions"]) {
    if (s.value("status", "") == "ok") continue;
    ++failed;
    std::cout << "nightly: FAILED " << s.value("session", "") << " ("
              << s.value("failed_step", std::string("?")) << "): " << s.value("error", "") << "\n";
  }
  for (const auto& a : n["alerts"])
    std::cout << "nightly: ALERT " << a.value("session", "") << ": " << a.value("message", "")
              << "\n";
  std::cout << "nightly: " << n["sessions"].size() << " sessions, " << failed << " failed, "
            << n["alerts"].size() << " alerts\n";
  if (snakemake_rc != 0) {
    std::cerr << "nightly: snakemake exited with " << snakemake_rc << "\n";
    return 1;
  }
  if (failed > 0) return 1;
  return n["alerts"].empty() ? 0 : 3;
}

}  // namespace

std::string WorkflowDir() {
  const char* env = std::getenv("STEREOCAL_WORKFLOW_DIR");
  return env && *env ? env : std::string(STEREOCAL_SOURCE_DIR) + "/workflows";
}

std::string SnakemakePath() {
  const char* env = std::getenv("STEREOCAL_SNAKEMAKE");
  return env && *env ? env : std::string(STEREOCAL_SOURCE_DIR) + "/.venv-workflow/bin/snakemake";
}

void NightlyOptions::Check() const {
  if (sessions.empty()) throw InputError("nightly: --sessions is required");
  if (reference.empty()) throw InputError("nightly: --reference is required");
  if (out.empty()) throw InputError("nightly: --out is required");
  if (jobs < 0) throw InputError("nightly: --jobs must be >= 1");
  if (!night.empty() && !ValidNight(night))
    throw InputError("--night '" + night + "': expected a date YYYY-MM-DD");
  for (const auto& kv : config) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError("--config '" + kv + "': expected KEY=VALUE");
    for (const char* k : kOwnKeys)
      if (kv.substr(0, eq) == k)
        throw InputError("--config '" + kv + "': " + k + " is set by nightly's own options");
    if (kv.substr(0, eq) == "method") CheckMethod(kv.substr(eq + 1));
  }
}

namespace {

// What the night runs on, checked before anything is written.
struct NightlyInputs {
  std::string snakefile, snakemake, thresholds, profile;  // profile: "" for a local run
  std::vector<std::string> sessions;
};

NightlyInputs CheckInputs(const NightlyOptions& o) {
  NightlyInputs in;
  const std::string wf = WorkflowDir();
  in.snakefile = wf + "/nightly/Snakefile";
  if (!fs::exists(in.snakefile))
    throw FileError(in.snakefile, "not found (set STEREOCAL_WORKFLOW_DIR)");
  in.snakemake = SnakemakePath();
  if (access(in.snakemake.c_str(), X_OK) != 0)
    throw FileError(in.snakemake, "not found: the workflow venv is missing; run tools/setup.sh");
  in.sessions = ListSessions(o.sessions);
  CheckReference(o.reference);
  in.thresholds =
      fs::absolute(o.thresholds.empty() ? wf + "/nightly/thresholds.yaml" : o.thresholds).string();
  if (!fs::is_regular_file(in.thresholds))
    throw FileError(in.thresholds, "thresholds file not found");
  // The index script owns the thresholds' format; it checks them before hours of work start.
  const std::string index_py = ReportDir() + "/make_index.py";
  if (RunProcess({Python(), index_py, "check-thresholds", in.thresholds}) != 0)
    throw FileError(in.thresholds, "thresholds rejected (see the message above)");
  in.profile = o.profile.empty() ? "" : ResolveProfile(o.profile);
  return in;
}

// OUT/nights/NIGHT/run-config.json, the workflow's configuration (a file rather than --config
// KEY=VALUE: session folder names may hold any character). With a storage profile every workflow
// path becomes a key under the bucket prefix, so the inputs must lie inside OUT (the local mirror
// of the bucket) and are given relative to it.
std::string WriteRunConfig(const NightlyOptions& o, const NightlyInputs& in, const std::string& out,
                           const std::string& night_dir, bool storage) {
  auto path_for_workflow = [&](const std::string& p) {
    const fs::path abs = fs::absolute(p).lexically_normal();
    if (!storage) return abs.string();
    const fs::path rel = abs.lexically_relative(fs::path(out).lexically_normal());
    if (rel.empty() || *rel.begin() == "..")
      throw FileError(p,
                      "must lie inside --out " + out + " with a storage profile (docs/nightly.md)");
    return rel.string();
  };
  nlohmann::json cfg = {{"sessions_dir", path_for_workflow(o.sessions)},
                        {"sessions", in.sessions},
                        {"reference", path_for_workflow(o.reference)},
                        {"night", o.night},
                        {"stereocal", o.self_exe.empty() ? SelfExe() : o.self_exe},
                        {"python", Python()},
                        {"report_dir", ReportDir()},
                        {"thresholds", in.thresholds}};
  for (const auto& kv : o.config) {
    const size_t eq = kv.find('=');
    cfg[kv.substr(0, eq)] = ParseConfigValue(kv.substr(eq + 1));
  }
  std::string cfg_path = night_dir + "/run-config.json";
  WriteFileAtomic(cfg_path, cfg.dump(2) + "\n");
  return cfg_path;
}

std::vector<std::string> SnakemakeArgv(const NightlyOptions& o, const NightlyInputs& in,
                                       const std::string& out, const std::string& cfg_path,
                                       bool storage) {
  std::vector<std::string> argv = {
      in.snakemake,   "--snakefile", in.snakefile,   "--directory",        out,
      "--configfile", cfg_path,      "--keep-going", "--rerun-incomplete", "--printshellcmds"};
  const int jobs =
      o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (in.profile.empty()) {
    argv.insert(argv.end(), {"--cores", std::to_string(jobs)});
  } else {
    argv.insert(argv.end(), {"--profile", in.profile});
    if (o.jobs > 0) argv.insert(argv.end(), {"--jobs", std::to_string(o.jobs)});
  }
  if (o.force) argv.push_back("--forceall");
  if (o.dry_run) {
    argv.push_back("--dry-run");
    if (storage) {
      std::cout << "nightly: dry run offline: the profile's storage bucket is not asked; jobs are "
                   "planned against "
                << out << "\n";
      argv.insert(argv.end(), {"--executor", "dryrun", "--default-storage-provider", "none"});
    }
  }
  return argv;
}

}  // namespace

int RunNightly(const NightlyOptions& o_in) {
  NightlyOptions o = o_in;
  o.Check();
  if (o.night.empty()) o.night = TodayUtc();
  const NightlyInputs in = CheckInputs(o);
  PrepareOut(o.out, {o.sessions, o.reference}, o.force);

  const std::string out = fs::absolute(o.out).string();
  const std::string night_dir = out + "/nights/" + o.night;
  fs::create_directories(night_dir);
  const bool storage = !in.profile.empty() && ProfileUsesStorage(in.profile);
  const std::string cfg_path = WriteRunConfig(o, in, out, night_dir, storage);
  const std::vector<std::string> argv = SnakemakeArgv(o, in, out, cfg_path, storage);
  std::cout << "nightly: night " << o.night << ", " << in.sessions.size() << " session(s)\n$";
  for (const auto& a : argv) std::cout << " '" << a << "'";
  std::cout << std::endl;
  const int rc = RunProcess(argv);
  if (o.dry_run) return rc == 0 ? 0 : 1;
  const int code = Summarize(night_dir + "/night.json", rc);
  std::cout << "index: " << out << "/index.html\n";
  return code;
}

}  // namespace stereocal::apps
