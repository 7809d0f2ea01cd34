// stereocal regress [--suite FILE] [--baseline FILE] [--update] [--force] [--json] [--out DIR]
//                   [--jobs N] [--cache DIR]
// The disparity-quality gate (docs/regression.md). Simulated sessions and the onshore reference
// are made here, with the simulator and `stereocal calibrate` run as child processes, and cached.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include "apps/commands.h"
#include "apps/run_process.h"
#include "core/error.h"
#include "core/version.h"
#include "eval/regress.h"
#include "sim/scenario.h"

namespace stereocal::apps {

namespace fs = std::filesystem;

namespace {

// The cache folder holds sessions/<key>/ and calibrations/<key>/, where the key names the preset,
// seed and frames and hashes the preset files and the software version (so an edited preset or a
// new version renders afresh). An exclusive lock on CACHE/.lock serialises processes sharing it;
// each entry is made in a temporary folder and renamed into place when complete.
class RegressCache {
 public:
  RegressCache(std::string dir, std::string exe) : dir_(std::move(dir)), exe_(std::move(exe)) {}

  std::string Session(const eval::RegressSessionSpec& s) {
    Lock lock(dir_);
    return SessionLocked(s);
  }

  std::string Reference(const eval::RegressSessionSpec& s) {
    Lock lock(dir_);
    const std::string session = SessionLocked(s);
    std::string final_dir = dir_ + "/calibrations/reference-" + Key(s);
    if (fs::exists(final_dir + "/.complete")) return final_dir;
    std::cerr << "regress: calibrating the reference on " << session << " (cached in " << final_dir
              << ")\n";
    return Make(final_dir, {"calibrate", "--session", session, "--out", "@OUT"},
                "calibrate " + session);
  }

 private:
  struct Lock {
    int fd = -1;
    explicit Lock(const std::string& dir) {
      std::error_code ec;
      fs::create_directories(dir, ec);
      if (ec) throw FileError(dir, "cannot create the regression cache: " + ec.message());
      fd = ::open((dir + "/.lock").c_str(), O_CREAT | O_RDWR, 0644);
      if (fd < 0 || ::flock(fd, LOCK_EX) != 0)
        throw FileError(dir + "/.lock", "cannot lock the regression cache");
    }
    ~Lock() {
      if (fd >= 0) ::close(fd);  // closing releases the lock
    }
  };

  std::string SessionLocked(const eval::RegressSessionSpec& s) {
    std::string final_dir = dir_ + "/sessions/" + Key(s);
    if (fs::exists(final_dir + "/.complete")) return final_dir;
    std::cerr << "regress: rendering " << s.preset << " (seed " << s.seed << ", " << s.frames
              << " pairs) into " << final_dir << "\n";
    return Make(final_dir,
                {"simulate", "--preset", s.preset, "--seed", std::to_string(s.seed), "--frames",
                 std::to_string(s.frames), "--quiet", "--out", "@OUT"},
                "simulate --preset " + s.preset);
  }

  // Runs `stereocal ARGS` with @OUT replaced by a temporary folder, then renames it to final_dir.
  std::string Make(const std::string& final_dir, std::vector<std::string> args,
                   const std::string& what) {
    const std::string tmp = final_dir + ".tmp" + std::to_string(::getpid());
    std::error_code ec;
    fs::remove_all(tmp, ec);
    fs::create_directories(fs::path(final_dir).parent_path(), ec);
    for (auto& a : args)
      if (a == "@OUT") a = tmp;
    args.insert(args.begin(), exe_);
    // The child's stdout goes to stderr: regress --json owns stdout.
    const int rc = RunProcess(args, /*stdout_to_stderr=*/true);
    if (rc != 0) {
      fs::remove_all(tmp, ec);
      if (rc == 2) throw InputError("regress: " + what + " rejected its input (see above)");
      throw RuntimeFailure("regress: " + what + " failed with exit code " + std::to_string(rc));
    }
    std::ofstream(tmp + "/.complete") << SoftwareVersion() << " " << SoftwareGit() << "\n";
    fs::remove_all(final_dir, ec);  // an incomplete entry left by an interrupted run
    fs::rename(tmp, final_dir, ec);
    if (ec) throw FileError(final_dir, "cannot move the cache entry into place: " + ec.message());
    return final_dir;
  }

  std::string Key(const eval::RegressSessionSpec& s) const {
    const std::string preset = sim::FindPreset(s.preset, exe_);
    std::string bytes = SoftwareVersion();
    for (const fs::path& p : {fs::path(preset), fs::path(preset).parent_path() / "rig.yaml"}) {
      std::ifstream f(p, std::ios::binary);
      std::ostringstream b;
      b << f.rdbuf();
      bytes += b.str();
    }
    uint64_t h = 1469598103934665603ull;  // FNV-1a: a content tag for the folder name, not security
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
    std::ostringstream k;
    k << s.preset << "-seed" << s.seed << "-frames" << s.frames << "-" << std::hex
      << (h & 0xffffffffffull);
    return k.str();
  }

  std::string dir_, exe_;
};

// A default path: relative to the working folder when it exists there, else to the source tree.
std::string DefaultPath(const std::string& relative) {
  if (fs::exists(relative)) return relative;
  return std::string(STEREOCAL_SOURCE_DIR) + "/" + relative;
}

struct RegressArgs {
  eval::RegressOptions options;
  std::string cache;
  bool json = false;
};

void AddRegressOptions(CLI::App* cmd, RegressArgs* a) {
  cmd->add_option("--suite", a->options.suite,
                  "suite file (default tests/regression/disparity.yaml)");
  cmd->add_option("--baseline", a->options.baseline,
                  "baseline file (default tests/baselines/disparity.json; recorded when missing)");
  cmd->add_flag("--update", a->options.update,
                "rewrite the baseline with the new values (refuses worse values without --force)");
  cmd->add_flag("--force", a->options.force,
                "with --update: record worse values too; overwrite a non-empty --out");
  cmd->add_flag("--json", a->json,
                "print {\"cases\": [...], \"pass\": bool} on stdout (tables on stderr)");
  cmd->add_option(
      "--out", a->options.out,
      "write index.html, regress.json, images and per-frame disparity/ground truth here");
  cmd->add_option("--jobs", a->options.jobs, "cases run in parallel (results do not depend on it)");
  cmd->add_option(
      "--cache", a->cache,
      "folder for rendered sessions and the reference calibration (default BUILD/regress-cache)");
}

int RunRegressCommand(RegressArgs& a) {
  eval::RegressOptions& o = a.options;
  if (o.suite.empty()) o.suite = DefaultPath("tests/regression/disparity.yaml");
  if (o.baseline.empty()) o.baseline = DefaultPath("tests/baselines/disparity.json");
  const std::string exe = SelfExe();
  auto cache = std::make_shared<RegressCache>(
      a.cache.empty() ? std::string(STEREOCAL_BUILD_DIR) + "/regress-cache" : a.cache, exe);
  eval::RegressProviders providers;
  providers.session = [cache](const eval::RegressSessionSpec& s) { return cache->Session(s); };
  providers.reference = [cache](const eval::RegressSessionSpec& s) { return cache->Reference(s); };
  const eval::RegressResult r = eval::RunRegress(o, providers);
  const std::string text = eval::RegressReportText(r);
  if (a.json) {
    std::cerr << text;
    std::cout << r.ToJson().dump(2) << "\n";
  } else {
    std::cout << text;
  }
  if (!r.worse.empty() || !r.refused.empty()) {
    std::set<std::string> names;
    for (const auto& v : {&r.worse, &r.refused})
      for (const auto& c : *v) names.insert(c.case_name);
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw QualityFailure("regress: " + std::to_string(r.worse.size() + r.refused.size()) +
                         " metrics worse than the baseline in: " + list);
  }
  if (r.errors() > 0)
    throw RuntimeFailure("regress: " + std::to_string(r.errors()) + " cases failed (status error)");
  return 0;
}

}  // namespace

void AddRegressCommand(CLI::App& root, Runner* run) {
  AddCommand<RegressArgs>(
      root, run, "regress",
      "disparity-quality gate: run the suite, compare with the baseline (exit 3 when worse)",
      AddRegressOptions, RunRegressCommand);
}

}  // namespace stereocal::apps
