// Loading dataset splits for evaluation.
#include "fingertrack/eval/dataset.h"

#include <gtest/gtest.h>

#include "eval_test_data.h"
#include "fingertrack/core/error.h"

namespace fingertrack::eval {
namespace {

TEST(Dataset, LoadsTheSplitAndCompleteFrames) {
  fingertrack::testing::TempDir d;
  const std::string m = testdata::write_dataset(
      d.path(),
      {testdata::make_session("S1_01", "S1", 40, 60.0,
                              [](int64_t t, int k) { return t < 10 && k == 2; }),
       testdata::make_session("S2_01", "S2", 30)},
      {"train", "test"});
  const LoadedSplit test = load_split(m, "test", AngleSource::kAuto);
  ASSERT_EQ(test.sequences.size(), 1u);
  EXPECT_EQ(test.sequences[0].name, "S2_01");
  const auto names = test.sequences[0].marker_names;
  const std::vector<double> rows = load_complete_frames(m, "train", names, 1000);
  EXPECT_EQ(rows.size(), size_t(30 * 9 * 3));  // frames 10..39
  EXPECT_EQ(load_complete_frames(m, "train", names, 5).size(), size_t(5 * 27));
  EXPECT_THROW(load_split(m, "val", AngleSource::kAuto), InputError);
  std::vector<std::string> other = names;
  other[0] = "NOPE";
  EXPECT_THROW(load_complete_frames(m, "train", other, 10), InputError);
}

TEST(Dataset, SessionsOfOneSplitShareALayout) {
  fingertrack::testing::TempDir d;
  Session a = testdata::make_session("S1_01", "S1", 10), b = testdata::make_session("S1_02", "S1", 10);
  std::swap(b.marker_names[0], b.marker_names[1]);
  const std::string m = testdata::write_dataset(d.path(), {a, b}, {"test", "test"});
  try {
    load_split(m, "test", AngleSource::kAuto);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("S1_02.h5: markers differ"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fingertrack::eval
