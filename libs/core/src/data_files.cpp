#include "fingertrack/core/data_files.h"

#include <cstdlib>
#include <filesystem>

namespace fingertrack::core {

namespace fs = std::filesystem;

std::string executable_path() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.string();
}

std::string data_dir() {
  if (const char* env = std::getenv("FINGERTRACK_DATA_DIR"); env && *env) return env;
  const std::string exe = executable_path();
  // Without /proc: the current folder's share/fingertrack, as good a guess as any.
  const fs::path bin = exe.empty() ? fs::path(".") : fs::path(exe).parent_path();
  return (bin.parent_path() / "share" / "fingertrack").lexically_normal().string();
}

std::string data_file(const std::string& relative) { return data_dir() + "/" + relative; }

}  // namespace fingertrack::core
