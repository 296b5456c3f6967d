// describe_session / describe_manifest / describe_path: what `inspect` prints.
#include <gmock/gmock.h>

#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/describe.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "session_fixture.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;

std::string describe(const std::string& path, double short_s = 0.36) {
  DescribeOptions o;
  o.path = path;
  o.short_threshold_s = short_s;
  std::ostringstream os;
  describe_path(o, os);
  return os.str();
}

std::string error_of(const std::string& path) {
  return fingertrack::testing::error_of([&] { describe(path); });
}

// A raw marker file (what a user has before anything is imported): rate, duration and the
// gaps of each of its markers, under its own names.
TEST(Describe, MarkerRecordingShowsRateDurationAndGaps) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("take.csv"),
                               "time,tip X,tip Y,tip Z,base X,base Y,base Z\n"
                               "0.0,1,2,3,4,5,6\n0.01,,,,4,5,6\n0.02,,,,4,5,6\n0.03,1,2,3,4,5,6\n");
  const std::string text = describe(dir.file("take.csv"));
  EXPECT_THAT(text, HasSubstr("a marker recording\n"));
  EXPECT_THAT(text, HasSubstr("frames           4\n"));
  EXPECT_THAT(text, HasSubstr("at 100 Hz, time 0.000 .. 0.030 s"));
  EXPECT_THAT(text, HasSubstr("markers          2, 25.00 % of marker-frames missing"));
  EXPECT_THAT(text, HasSubstr("  tip                       50.00           1      0.020\n"));
  EXPECT_THAT(text, HasSubstr("use              track --in"));
  // The real Qualisys export: all 21 of its markers (positions are not shown, so units do not matter).
  const std::string tsv = describe(fingertrack::testing::shared_data("qualisys-glove/recording.tsv"));
  EXPECT_THAT(tsv, HasSubstr("frames           6000\n"));
  EXPECT_THAT(tsv, HasSubstr("markers          21,"));
  EXPECT_THAT(tsv, HasSubstr("  pillow_right "));
}

TEST(Describe, SessionShowsAttributesGroupsAndStatistics) {
  TempDir dir;
  Session s = testing::make_fixture_session();
  s.source = SessionSource::kRecorded;
  write_session(dir.file("s.h5"), s);
  const std::string text = describe(dir.file("s.h5"));
  EXPECT_THAT(text, HasSubstr("format version   2\n"));
  EXPECT_THAT(text, HasSubstr("source           recorded\n"));
  EXPECT_THAT(text, HasSubstr("hand model       fixture ("));
  EXPECT_THAT(text, HasSubstr("groups           markers imu truth fused pred\n"));
  EXPECT_THAT(text, HasSubstr("valid 99.6 % (2490 / 2500 frames)"));
}

TEST(Describe, ManifestListsSessionsAndRefusesAnUnreadableOne) {
  TempDir dir;
  testing::FixtureOptions fo;
  fo.frames = 100;
  Manifest m;
  m.name = "two";
  for (const char* name : {"A", "B"}) {
    Session s = testing::make_fixture_session(fo);
    s.subject = name;
    write_session(dir.file(std::string(name) + ".h5"), s);
    m.sessions.push_back({std::string(name) + ".h5", "", name, name == std::string("A") ? "train" : "test"});
  }
  write_manifest(dir.path(), m);
  EXPECT_THAT(describe(dir.path()), HasSubstr("all              2 sessions, 200 frames"));
  core::write_text_file_atomic(dir.file("B.h5"), "x");
  DescribeOptions o;
  o.path = dir.file("manifest.toml");
  std::ostringstream os;
  EXPECT_THROW(describe_path(o, os), core::InputError);
  EXPECT_THAT(os.str(), HasSubstr("B.h5"));
  EXPECT_THAT(os.str(), HasSubstr("ERROR "));
}

TEST(Describe, HandModelIsNotReadAsAManifest) {
  const std::string model = testing::config_path("hand/pavllo2018.toml");
  const std::string e = error_of(model);
  EXPECT_EQ(e, model + ": this is a hand model, not a dataset manifest; use `fingertrack model check` to check it");
  TempDir dir;
  core::write_text_file_atomic(dir.file("m.toml"), "[[bone]]\nname = \"wrist\"\n");
  EXPECT_THAT(error_of(dir.file("m.toml")), HasSubstr("this is a hand model"));
  // A manifest with a typo is still a manifest error.
  core::write_text_file_atomic(dir.file("t.toml"), "name = \"x\"\nsesions = []\n");
  EXPECT_THAT(error_of(dir.file("t.toml")), HasSubstr("sesions"));
}

TEST(Describe, OptionsAreValidated) {
  EXPECT_EQ(error_of(""), "inspect: no file given");
  try {
    describe("x.h5", 0.0);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--short is 0"));
  }
}

}  // namespace
}  // namespace fingertrack::io
