// Process-wide log level and message prefixes (stderr).
#include <gmock/gmock.h>

#include "fingertrack/core/log.h"

namespace fingertrack::core {
namespace {

class Log : public ::testing::Test {
 protected:
  void SetUp() override { saved_ = log_level(); }
  void TearDown() override { set_log_level(saved_); }
  LogLevel saved_ = LogLevel::kInfo;
};

TEST_F(Log, LevelFiltersAndPrefixes) {
  set_log_level(LogLevel::kInfo);
  ::testing::internal::CaptureStderr();
  log_debug("hidden ", 1);
  log_info("loaded ", 3, " sessions");
  log_warn("fps ", 59.94, " is not 60");
  const std::string out = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "loaded 3 sessions\nwarning: fps 59.94 is not 60\n");

  set_log_level(LogLevel::kDebug);
  EXPECT_EQ(log_level(), LogLevel::kDebug);
  ::testing::internal::CaptureStderr();
  log_debug("shown");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "debug: shown\n");

  set_log_level(LogLevel::kError);
  ::testing::internal::CaptureStderr();
  log_info("x");
  log_warn("y");
  log_message(LogLevel::kError, "bad");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "error: bad\n");
}

}  // namespace
}  // namespace fingertrack::core
