#include "fingertrack/core/process.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <filesystem>

extern char** environ;

namespace fingertrack::core {

int run_program(const std::vector<std::string>& args, std::string* output) {
  if (args.empty()) return -1;
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  int fds[2] = {-1, -1};
  if (pipe(fds) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  std::string text;
  if (rc == 0) {
    char buf[4096];
    for (;;) {
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n > 0) text.append(buf, size_t(n));
      else if (n == 0 || errno != EINTR) break;
    }
  }
  close(fds[0]);
  if (output) *output = text;
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

PlotRun run_plot_script(const std::string& python, const std::string& script,
                        const std::vector<std::string>& args, const std::string& figures_dir) {
  namespace fs = std::filesystem;
  PlotRun r;
  std::error_code ec;
  if (!fs::exists(script, ec)) {
    r.problem = "plot script " + script + " not found";
    return r;
  }
  if (!fs::exists(python, ec)) {
    r.problem = "python interpreter " + python + " not found";
    return r;
  }
  std::vector<std::string> argv = {python, script};
  argv.insert(argv.end(), args.begin(), args.end());
  std::string output;
  const int status = run_program(argv, &output);
  if (status < 0) {
    r.problem = "cannot run " + python + " " + script;
    return r;
  }
  if (status != 0) {
    // The last line a Python script prints before failing names the error.
    while (!output.empty() && std::isspace(static_cast<unsigned char>(output.back()))) output.pop_back();
    const size_t eol = output.rfind('\n');
    const std::string last = output.substr(eol == std::string::npos ? 0 : eol + 1, 200);
    r.problem = script + " failed (exit " + std::to_string(status) + "; is matplotlib installed for " + python +
                "?): " + last;
    return r;
  }
  r.ok = true;
  if (!figures_dir.empty())
    for (const auto& e : fs::directory_iterator(figures_dir, ec))
      if (e.path().extension() == ".png") r.figures.push_back(e.path().filename().string());
  std::sort(r.figures.begin(), r.figures.end());
  return r;
}

}  // namespace fingertrack::core
