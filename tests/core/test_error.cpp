// The two kinds of failure and their messages.
#include <gmock/gmock.h>

#include "fingertrack/core/error.h"

namespace fingertrack::core {
namespace {

using ::testing::HasSubstr;

TEST(InputError, MessageIsWhereThenWhat) {
  const InputError e("data/s.h5:/markers/p_W", "shape [3] expected [3, 9, 3]");
  EXPECT_STREQ(e.what(), "data/s.h5:/markers/p_W: shape [3] expected [3, 9, 3]");
  EXPECT_EQ(e.where(), "data/s.h5:/markers/p_W");
  const InputError bare("", "no input given");
  EXPECT_STREQ(bare.what(), "no input given");
  const Error& base = e;  // both kinds share a base the commands can catch
  EXPECT_THAT(base.what(), HasSubstr("p_W"));
}

TEST(OneLineMessage, EscapesControlBytesAndKeepsTheFirstLine) {
  EXPECT_EQ(one_line_message("take.c3d: label 'A\x01\x7f' is odd"), "take.c3d: label 'A\\x01\\x7f' is odd");
  EXPECT_EQ(one_line_message("setup failed\nframe 1\nframe 2\n"), "setup failed [2 more line(s) not shown]");
  EXPECT_EQ(one_line_message("plain, caf\xc3\xa9\n"), "plain, caf\xc3\xa9");  // UTF-8 kept
  EXPECT_EQ(one_line_message(""), "");
}

TEST(FtCheckInput, ThrowsOnlyWhenFalseWithConcatenatedMessage) {
  EXPECT_NO_THROW(FT_CHECK_INPUT(1 + 1 == 2, "cfg.toml", "never"));
  try {
    const int rows = 7;
    FT_CHECK_INPUT(rows == 9, "cfg.toml:4", "hidden has ", rows, " rows, expected ", 9);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cfg.toml:4: hidden has 7 rows, expected 9");
  }
}

TEST(FtAssert, IsAnInternalErrorWithExpressionAndPlace) {
  try {
    const int n = -1;
    FT_ASSERT(n >= 0, "n = ", n);
    ADD_FAILURE();
  } catch (const InternalError& e) {
    EXPECT_THAT(e.what(), HasSubstr("internal error: n = -1"));
    EXPECT_THAT(e.what(), HasSubstr("n >= 0 failed at"));
    EXPECT_THAT(e.what(), HasSubstr("test_error.cpp:"));
  }
  EXPECT_NO_THROW(FT_ASSERT(true, "fine"));
  // An internal error is not mistaken for a user error.
  bool as_input = false;
  try {
    FT_ASSERT(false, "x");
  } catch (const InputError&) {
    as_input = true;
  } catch (const InternalError&) {
  }
  EXPECT_FALSE(as_input);
}

}  // namespace
}  // namespace fingertrack::core
