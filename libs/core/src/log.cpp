#include "fingertrack/core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace fingertrack::core {
namespace {
std::atomic<int>& level_storage() {
  static std::atomic<int> level{int(LogLevel::kInfo)};
  return level;
}
std::mutex& output_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

void set_log_level(LogLevel level) { level_storage() = int(level); }
LogLevel log_level() { return LogLevel(level_storage().load()); }

void log_message(LogLevel level, const std::string& message) {
  static const char* const kPrefix[] = {"debug: ", "", "warning: ", "error: ", ""};
  std::lock_guard<std::mutex> lock(output_mutex());
  std::fprintf(stderr, "%s%s\n", kPrefix[int(level)], message.c_str());
  std::fflush(stderr);
}

}  // namespace fingertrack::core
