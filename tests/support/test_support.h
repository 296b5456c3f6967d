#pragma once
// Shared helpers for the tests: paths to the reference data, temporary directories and
// running the fingertrack command line.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "fingertrack/core/error.h"

namespace fingertrack::testing {

inline std::string source_dir() { return FT_SOURCE_DIR; }
// ../shared/data relative to the project root; tests needing it fail loudly when absent.
inline std::string shared_data(const std::string& rel) {
  const std::string p = std::string(FT_SHARED_DATA_DIR) + "/" + rel;
  if (!std::filesystem::exists(p)) {
    ADD_FAILURE() << "reference data missing: " << p
                  << " (expected ../shared/data beside the project checkout)";
  }
  return p;
}
inline std::string config_path(const std::string& rel) { return source_dir() + "/configs/" + rel; }

// A fresh directory under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "fttest-XXXXXX").string();
    char* p = mkdtemp(tmpl.data());
    if (!p) throw std::runtime_error("mkdtemp failed");
    path_ = p;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs `fingertrack <args>` through the shell, capturing its output.
inline CommandResult run_cli(const std::string& args) {
  CommandResult r;
  const std::string cmd = std::string(FT_CLI_PATH) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The message of the InputError `f` throws, or "(no error)".
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace fingertrack::testing
