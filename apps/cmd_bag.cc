// stereocal import-bag / export-bag: ROS bags (ROS1 .bag, ROS2 sqlite3/MCAP folders, bare .mcap)
// to session folders and back. The work is done by the Python package tools/bagio with rosbags
// (the reference reader/writer of all three formats without a ROS installation), run with the
// project's venv; this file finds that venv, passes the options on and checks the result.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "core/error.h"
#include "core/session.h"

namespace stereocal::apps {

namespace {

namespace fs = std::filesystem;

std::string SourceDir() {
  if (const char* s = std::getenv("STEREOCAL_SOURCE_DIR")) return s;
  return STEREOCAL_SOURCE_DIR;
}

// The venv's python: $STEREOCAL_VENV/bin/python, else <source>/.venv/bin/python.
std::string FindPython() {
  const char* env = std::getenv("STEREOCAL_VENV");
  const std::string venv = env ? std::string(env) : SourceDir() + "/.venv";
  std::string python = venv + "/bin/python";
  if (::access(python.c_str(), X_OK) != 0) {
    throw RuntimeFailure(
        "the Python environment for ROS bags is missing: " + python + " does not exist. Run `" +
        SourceDir() +
        "/tools/setup.sh` to create it (it installs the pinned rosbags from tools/requirements.txt"
        " into .venv), or set STEREOCAL_VENV to a venv that has them");
  }
  return python;
}

// Runs `python -m bagio ARGS` with tools/ on PYTHONPATH; returns its exit code (stdio shared).
int RunBagio(const std::vector<std::string>& args) {
  const std::string python = FindPython();
  std::vector<std::string> argv_s = {python, "-m", "bagio"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(argv_s.size() + 1);
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const char* old_path = std::getenv("PYTHONPATH");
  const std::string pythonpath =
      SourceDir() + "/tools" + (old_path && *old_path ? std::string(":") + old_path : "");
  std::cout.flush();
  const pid_t pid = ::fork();
  if (pid < 0)
    throw RuntimeFailure(std::string("cannot start ") + python + ": " + std::strerror(errno));
  if (pid == 0) {
    ::setenv("PYTHONPATH", pythonpath.c_str(), 1);
    ::execv(python.c_str(), argv.data());
    std::cerr << "stereocal: cannot run " << python << ": " << std::strerror(errno) << "\n";
    ::_exit(1);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw RuntimeFailure(std::string("waitpid: ") + std::strerror(errno));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  std::cerr << "stereocal: " << python << " -m bagio ended by signal " << WTERMSIG(status) << "\n";
  return 1;
}

struct ImportArgs {
  std::string bag, mapping, out, start, end;
  double max_pair_dt_ms = -1;
  int every = 1, threads = 2;
  bool force = false, quiet = false;
};

struct ExportArgs {
  std::string session, out, format = "ros1";
  bool compressed = false, force = false, quiet = false;
};

int RunImport(const ImportArgs& a) {
  std::vector<std::string> args = {"import",
                                   "--bag",
                                   a.bag,
                                   "--mapping",
                                   a.mapping,
                                   "--out",
                                   a.out,
                                   "--every",
                                   std::to_string(a.every),
                                   "--threads",
                                   std::to_string(a.threads)};
  if (!a.start.empty()) args.insert(args.end(), {"--start", a.start});
  if (!a.end.empty()) args.insert(args.end(), {"--end", a.end});
  if (a.max_pair_dt_ms >= 0)
    args.insert(args.end(), {"--max-pair-dt-ms", FormatDouble(a.max_pair_dt_ms)});
  if (a.force) args.push_back("--force");
  if (a.quiet) args.push_back("--quiet");
  const int code = RunBagio(args);
  if (code != 0) return code;
  // The written folder must open with the C++ reader, with the pairs import-bag counted.
  const Session s = Session::Open(a.out);
  std::cout << "import-bag: " << a.out << " opens: " << s.Pairs().size()
            << " stereo pairs at tolerance " << s.PairToleranceText() << "\n";
  return 0;
}

int RunExport(const ExportArgs& a) {
  // The session is validated by core first: its errors name the file and line.
  Session::Open(a.session);
  std::vector<std::string> args = {"export", "--session", a.session, "--out",
                                   a.out,    "--format",  a.format};
  if (a.compressed) args.push_back("--compressed");
  if (a.force) args.push_back("--force");
  if (a.quiet) args.push_back("--quiet");
  return RunBagio(args);
}

void AddImportOptions(CLI::App* cmd, ImportArgs* a) {
  cmd->add_option("--bag", a->bag, "ROS1 .bag, ROS2 bag folder (sqlite3 or MCAP) or .mcap file")
      ->required();
  cmd->add_option("--mapping", a->mapping, "mapping file (YAML, docs/bags.md)")->required();
  cmd->add_option("--out", a->out, "session folder to write")->required();
  cmd->add_option("--start", a->start,
                  "first time: ns since the epoch, or seconds after the bag start as 12.5s");
  cmd->add_option("--end", a->end, "last time (same forms as --start)");
  cmd->add_option("--max-pair-dt-ms", a->max_pair_dt_ms,
                  "stereo pairing tolerance, ms (default: the mapping's max_pair_dt_ms, else 5)");
  cmd->add_option("--every", a->every, "keep every N-th stereo pair")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", a->threads, "image decoding/encoding threads")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--force", a->force, "replace a non-empty --out");
  cmd->add_flag("--quiet", a->quiet, "no progress on stderr");
}

void AddExportOptions(CLI::App* cmd, ExportArgs* a) {
  cmd->add_option("--session", a->session, "session folder")->required();
  cmd->add_option("--out", a->out,
                  "bag to write: NAME.bag (ros1), a folder (ros2, mcap) or NAME.mcap (bare mcap)")
      ->required();
  cmd->add_option("--format", a->format, "ros1 | ros2 (sqlite3) | mcap")
      ->check(CLI::IsMember({"ros1", "ros2", "mcap"}))
      ->capture_default_str();
  cmd->add_flag("--compressed", a->compressed, "images as sensor_msgs/CompressedImage (PNG)");
  cmd->add_flag("--force", a->force, "replace an existing bag and mapping file");
  cmd->add_flag("--quiet", a->quiet, "no progress on stderr");
}

}  // namespace

void AddBagCommands(CLI::App& root, Runner* run) {
  AddCommand<ImportArgs>(root, run, "import-bag",
                         "ROS bag (ROS1 .bag, ROS2 folder, .mcap) + mapping file -> session folder",
                         AddImportOptions, RunImport);
  AddCommand<ExportArgs>(root, run, "export-bag",
                         "session folder -> ROS bag, plus PATH.mapping.yaml that imports it back",
                         AddExportOptions, RunExport);
}

}  // namespace stereocal::apps
