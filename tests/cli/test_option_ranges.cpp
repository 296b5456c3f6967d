// Options out of range are refused by the command line, before anything is read, with a
// message in the user's terms (the option's name and unit, no 300-digit bounds).
#include <gmock/gmock.h>

#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::run_cli;

TEST(OptionRanges, SeedsBelowZeroAreNamedWithoutTheRangeOfADouble) {
  for (const char* cmd : {"track --model m.pt --in s.h5 --h5 o.h5", "train --dataset d", "evaluate --model m.pt --dataset d --out e"}) {
    SCOPED_TRACE(cmd);
    const testing::CommandResult r = run_cli(std::string(cmd) + " --seed -1");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_THAT(r.output, HasSubstr("--seed: '-1' is not a whole number >= 0"));
    EXPECT_THAT(r.output, Not(HasSubstr("1797693134862315")));
  }
}

TEST(OptionRanges, TrainRefusesZeroThreadsAndEpochsInsteadOfUsingTheConfigs) {
  testing::CommandResult r = run_cli("train --dataset d --max-epochs 0");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--max-epochs: Value 0 not in range 1"));
  r = run_cli("train --dataset d --threads -3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--threads: Value -3 not in range 1 to 256"));
}

TEST(OptionRanges, FingerCorrectionIsCheckedInDegrees) {
  const testing::CommandResult r = run_cli("track --model m.pt --in s.h5 --h5 o.h5 --max-finger-correction-deg 500");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--max-finger-correction-deg: 500 is not in [0, 180] degrees"));
  EXPECT_THAT(r.output, Not(HasSubstr("rad")));
}

}  // namespace
}  // namespace fingertrack
