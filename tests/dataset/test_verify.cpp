// `dataset split` options: the --by time ranges and what they may not do. (Splitting a
// built dataset end to end is in tests/cli/test_dataset.cpp.)
#include "fingertrack/dataset/verify.h"

#include <gmock/gmock.h>

#include "fingertrack/core/error.h"
#include "test_support.h"

namespace fingertrack::dataset {
namespace {

using ::testing::HasSubstr;
using testing::error_of;

SplitOptions by_time(const std::string& val, const std::string& test) {
  SplitOptions o;
  o.by = "time";
  o.val_range = val;
  o.test_range = test;
  o.out = "by_time.toml";
  return o;
}

TEST(SplitOptions, TimeRangesAreFractionsOfEachTake) {
  const TimeRange r = parse_time_range("0.7:1.0", "--test-range");
  EXPECT_EQ(r.begin, 0.7);
  EXPECT_EQ(r.end, 1.0);
  EXPECT_EQ(parse_time_range("0:0.25", "x").end, 0.25);
  for (const char* bad : {"0.7", "0.7-1.0", "0.7:1.0x", "1.0:0.7", "0.5:0.5", "-0.1:0.5", "0.5:1.5", "nan:1"})
    EXPECT_THAT(error_of([&] { parse_time_range(bad, "--test-range"); }), HasSubstr("--test-range")) << bad;
  EXPECT_THAT(error_of([&] { parse_time_range("0.7", "--val-range"); }), HasSubstr("expected BEGIN:END"));
}

TEST(SplitOptions, ByTimeRefusesOverlapsAndAnEmptyTrainSplit) {
  EXPECT_NO_THROW(by_time("0.6:0.7", "0.7:1.0").validate());
  EXPECT_NO_THROW(by_time("", "0.8:1.0").validate());
  EXPECT_NO_THROW(by_time("0:0.1", "0.9:1").validate());  // train in the middle
  EXPECT_THAT(error_of([] { by_time("0.6:0.8", "0.7:1.0").validate(); }),
              HasSubstr("0.7:1.0 overlaps --val-range 0.6:0.8"));
  EXPECT_THAT(error_of([] { by_time("0:0.7", "0.7:1").validate(); }), HasSubstr("nothing is left for train"));
  EXPECT_THAT(error_of([] { by_time("", "0:1").validate(); }), HasSubstr("leaves nothing for train"));
  EXPECT_THAT(error_of([] { by_time("0.6:0.7", "").validate(); }), HasSubstr("--by time needs the test part"));
  SplitOptions o = by_time("", "0.8:1");
  o.test = {"S1"};
  EXPECT_THAT(error_of([&] { o.validate(); }), HasSubstr("--by time splits every take"));
  o = by_time("", "0.8:1");
  o.by = "subject";
  o.test = {"S1"};
  EXPECT_THAT(error_of([&] { o.validate(); }), HasSubstr("--val-range / --test-range go with --by time"));
  o.by = "week";
  EXPECT_THAT(error_of([&] { o.validate(); }), HasSubstr("must be subject, session, kfold or time"));
}

}  // namespace
}  // namespace fingertrack::dataset
