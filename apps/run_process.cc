#include "apps/run_process.h"

#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include "core/error.h"

extern char** environ;

namespace stereocal::apps {

namespace fs = std::filesystem;

int RunProcess(const std::vector<std::string>& argv, bool stdout_to_stderr) {
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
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

std::string SelfExe() { return fs::read_symlink("/proc/self/exe").string(); }

std::string ReportDir() {
  const char* env = std::getenv("STEREOCAL_REPORT_DIR");
  std::string dir = env && *env ? env : std::string(STEREOCAL_SOURCE_DIR) + "/report";
  if (!fs::exists(dir + "/make_report.py")) {
    throw RuntimeFailure(
        dir + "/make_report.py: not found (set STEREOCAL_REPORT_DIR to the report/ folder)");
  }
  return dir;
}

std::string Python() { return STEREOCAL_PYTHON; }

}  // namespace stereocal::apps
