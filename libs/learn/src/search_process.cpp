// The search's trials as child processes of the fingertrack executable.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/learn/search.h"
#include "fingertrack/learn/train_options.h"

extern char** environ;

namespace fingertrack::learn {

namespace {

std::string self_executable() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  FT_CHECK_INPUT(!ec, "train --search", "cannot find the fingertrack executable: ", ec.message());
  return p.string();
}

std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  const size_t nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

}  // namespace

TrialRunner subprocess_trial_runner(const std::string& dataset, const std::string& models,
                                    const std::string& search_dir, std::string exe) {
  if (exe.empty()) exe = self_executable();
  return [=](const SearchTrial& trial, const std::string& run_dir) {
    const std::string config = search_dir + "/trials/" + trial.name + ".toml";
    const std::string log = search_dir + "/trials/" + trial.name + ".log";
    core::write_text_file_atomic(config, to_toml(trial.options));
    const std::string data = trial.dataset.empty() ? dataset : trial.dataset;  // k-fold: the fold's
    std::vector<std::string> args = {exe,      "--quiet", "train", "--dataset", data,    "--model",
                                     models,   "--config", config, "--out",     run_dir};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    TrialOutcome o;
    if (rc != 0) {
      o.error = "cannot start " + exe;
      return o;
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::string msg;
      try {
        msg = last_line(core::read_text_file(log));
      } catch (const core::InputError&) {
      }
      o.error = msg.empty() ? "trial process failed (see " + log + ")" : msg;
      return o;
    }
    return outcome_from_run(run_dir);
  };
}

}  // namespace fingertrack::learn
