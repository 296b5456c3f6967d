#include "fingertrack/core/process.h"

#include <gtest/gtest.h>

namespace fingertrack {
namespace {

TEST(Process, ExitCodeAndOutputOfAProgram) {
  std::string out;
  EXPECT_EQ(run_program({"/bin/sh", "-c", "echo to-stdout; echo to-stderr >&2; exit 3"}, &out), 3);
  EXPECT_NE(out.find("to-stdout"), std::string::npos) << out;
  EXPECT_NE(out.find("to-stderr"), std::string::npos) << out;
  // Arguments go through as they are (no shell splitting or expansion).
  EXPECT_EQ(run_program({"/bin/sh", "-c", "test \"$0\" = 'a b $HOME'", "a b $HOME"}), 0);
  EXPECT_EQ(run_program({"/no/such/program"}, &out), -1);
  EXPECT_EQ(run_program({}), -1);
}

}  // namespace
}  // namespace fingertrack
