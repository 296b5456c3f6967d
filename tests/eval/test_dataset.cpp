// Loading dataset splits for evaluation.
#include "fingertrack/eval/dataset.h"

#include <gtest/gtest.h>

#include "eval_test_data.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"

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
  EXPECT_THROW(load_split(m, "val", AngleSource::kAuto), core::InputError);
  std::vector<std::string> other = names;
  other[0] = "NOPE";
  EXPECT_THROW(load_complete_frames(m, "train", other, 10), core::InputError);
}

// A manifest entry's time range (dataset split --by time) is honoured: the sequence holds
// only its frames, and two pieces of one file are two sequences.
TEST(Dataset, EntriesWithATimeRangeHoldOnlyItsFrames) {
  fingertrack::testing::TempDir d;
  testdata::write_dataset(d.path(), {testdata::make_session("S1_01", "S1", 40, 60.0, [](int64_t t, int k) {
                            return t < 10 && k == 2;
                          })},
                          {"train"});
  core::write_text_file_atomic(d.file("by_time.toml"),
                         "allow_subject_overlap = true\n"
                         "[[sessions]]\nfile = 'S1_01.h5'\nsubject = 'S1'\nsplit = 'train'\nend_s = 0.25\n"
                         "[[sessions]]\nfile = 'S1_01.h5'\nsubject = 'S1'\nsplit = 'test'\nstart_s = 0.25\n");
  const LoadedSplit test = load_split(d.file("by_time.toml"), "test", AngleSource::kAuto);
  ASSERT_EQ(test.sequences.size(), 1u);
  EXPECT_EQ(test.sequences[0].num_frames, 25);  // frames 15..39 (t = 15 / 60 = 0.25 s on)
  EXPECT_EQ(test.sequences[0].name, "S1_01@0.25-s");
  // Complete train frames: 10..14 of the first 15.
  const std::vector<double> rows = load_complete_frames(d.file("by_time.toml"), "train", test.sequences[0].marker_names, 1000);
  EXPECT_EQ(rows.size(), size_t(5 * 9 * 3));
}

TEST(Dataset, SessionsOfOneSplitShareALayout) {
  fingertrack::testing::TempDir d;
  io::Session a = testdata::make_session("S1_01", "S1", 10), b = testdata::make_session("S1_02", "S1", 10);
  std::swap(b.marker_names[0], b.marker_names[1]);
  const std::string m = testdata::write_dataset(d.path(), {a, b}, {"test", "test"});
  try {
    load_split(m, "test", AngleSource::kAuto);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("session 'S1_02.h5' has another marker layout than 'S1_01.h5': attribute marker_names has name 0 is"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fingertrack::eval
