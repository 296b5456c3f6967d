// Dataset manifests: parsing, validation rules, writing, and the session cross-check.
#include <gmock/gmock.h>

#include <cmath>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "session_fixture.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;

const char* kGood = R"(name = "tiny"
[[sessions]]
file = "S1_01.h5"
subject = "S1"
split = "train"

[[sessions]]
file = "sub/S2_01.h5"
subject = "S2"
split = "val"

[[sessions]]
file = "S3_01.h5"
subject = "S3"
split = "test"
)";

// Writes `text` as DIR/manifest.toml and expects read_manifest to fail naming `parts`.
void expect_bad(const std::string& text, const std::vector<std::string>& parts) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("manifest.toml"), text);
  try {
    read_manifest(dir.path());
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir.file("manifest.toml")));
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p));
  }
}

TEST(Manifest, ReadsEntriesAndResolvesPaths) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("manifest.toml"), kGood);
  for (const std::string& p : {dir.path(), dir.file("manifest.toml")}) {
    const Manifest m = read_manifest(p);
    EXPECT_EQ(m.name, "tiny");
    EXPECT_EQ(m.path, dir.file("manifest.toml"));
    EXPECT_FALSE(m.allow_subject_overlap);
    ASSERT_EQ(m.sessions.size(), 3u);
    EXPECT_EQ(m.sessions[1].file, "sub/S2_01.h5");
    EXPECT_EQ(m.sessions[1].path, dir.file("sub/S2_01.h5"));
    EXPECT_EQ(m.sessions[1].subject, "S2");
    ASSERT_EQ(m.split("train").size(), 1u);
    EXPECT_EQ(m.split("train")[0]->subject, "S1");
    EXPECT_EQ(m.split("test")[0]->file, "S3_01.h5");
    EXPECT_TRUE(m.split("nothing").empty());
  }
}

TEST(Manifest, NameDefaultsToTheFolder) {
  TempDir dir;
  std::filesystem::create_directories(dir.file("mydata"));
  core::write_text_file_atomic(dir.file("mydata/manifest.toml"), "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\n");
  EXPECT_EQ(read_manifest(dir.file("mydata")).name, "mydata");
}

TEST(Manifest, RejectsBadContentNamingFileAndLine) {
  expect_bad("name = \"x\"\nsplits = 3\n", {":2", "unknown key 'splits'"});
  expect_bad("[[sessions]]\nfile = \"a.h5\"\nsubject = \"A\"\nsplit = \"train\"\nweight = 2\n",
             {":5", "unknown key 'weight' in [[sessions]]"});
  expect_bad("[[sessions]]\nfile = \"a.h5\"\nsubject = \"A\"\nsplit = \"training\"\n",
             {":1", "split 'training' is not one of train, val, test"});
  expect_bad("[[sessions]]\nfile = \"a.h5\"\nsplit = \"train\"\n", {":1", "no 'subject'"});
  expect_bad("[[sessions]]\nfile = 5\nsubject = \"A\"\nsplit = \"train\"\n", {":2", "'file' must be a string"});
  expect_bad("[[sessions]]\nfile = \"\"\nsubject = \"A\"\nsplit = \"train\"\n", {"'file' is empty"});
  expect_bad("name = \"x\"\n", {"no [[sessions]] entries"});
  expect_bad("name = \"x\"\nsessions = [1, 2]\n", {":2", "array of tables"});
  expect_bad("allow_subject_overlap = \"yes\"\n", {":1", "true or false"});
  expect_bad("name = \"x\n", {":1"});  // TOML syntax error, with its line
  expect_bad(
      "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\n"
      "[[sessions]]\nfile='./a.h5'\nsubject='A'\nsplit='val'\n",
      {":5", "'./a.h5' is listed twice (also entry 1)"});
  expect_bad(
      "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\n"
      "[[sessions]]\nfile='b.h5'\nsubject='A'\nsplit='test'\n",
      {"subject 'A' has sessions in both train and test"});
}

TEST(Manifest, SubjectOverlapCanBeAllowed) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("manifest.toml"),
                         "allow_subject_overlap = true\n"
                         "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\n"
                         "[[sessions]]\nfile='b.h5'\nsubject='A'\nsplit='test'\n");
  const Manifest m = read_manifest(dir.path());
  EXPECT_TRUE(m.allow_subject_overlap);
  EXPECT_EQ(m.sessions.size(), 2u);
}

TEST(Manifest, MissingManifestIsAnInputError) {
  TempDir dir;
  EXPECT_THROW(read_manifest(dir.path()), core::InputError);
  EXPECT_THROW(read_manifest(dir.file("none.toml")), core::InputError);
}

TEST(Manifest, WriteThenReadRoundTrips) {
  TempDir dir;
  Manifest m;
  m.name = "round \"trip\"";
  m.allow_subject_overlap = true;
  m.sessions.push_back({"a.h5", "", "S1", "train"});
  m.sessions.push_back({"", dir.file("deep/b.h5"), "S\u00e9", "test"});  // file from path
  write_manifest(dir.path(), m);
  const Manifest r = read_manifest(dir.path());
  EXPECT_EQ(r.name, m.name);
  EXPECT_TRUE(r.allow_subject_overlap);
  ASSERT_EQ(r.sessions.size(), 2u);
  EXPECT_EQ(r.sessions[0].path, dir.file("a.h5"));
  EXPECT_EQ(r.sessions[1].file, "deep/b.h5");
  EXPECT_EQ(r.sessions[1].subject, "S\u00e9");
  EXPECT_EQ(r.sessions[1].split, "test");

  // An invalid manifest is refused and leaves the existing file alone.
  const std::string before = core::read_text_file(dir.file("manifest.toml"));
  m.sessions[0].split = "holdout";
  EXPECT_THROW(write_manifest(dir.path(), m), core::InputError);
  EXPECT_EQ(core::read_text_file(dir.file("manifest.toml")), before);
}

// Time ranges (dataset split --by time): one file in several entries with disjoint
// [start_s, end_s); overlapping ranges of one file are refused, naming both.
TEST(Manifest, TimeRangesRoundTripAndMayNotOverlap) {
  TempDir dir;
  Manifest m;
  m.name = "by time";
  m.allow_subject_overlap = true;
  ManifestEntry a{"a.h5", "", "S1", "train"}, b = a, c = a;
  a.end_s = 0.1 * 3;  // not exactly representable: must read back bit-equal
  b.split = "val";
  b.start_s = a.end_s;
  b.end_s = 7;
  c.split = "test";
  c.start_s = 7;
  m.sessions = {a, b, c};
  write_manifest(dir.path(), m);
  const Manifest r = read_manifest(dir.path());
  ASSERT_EQ(r.sessions.size(), 3u);
  EXPECT_TRUE(std::isnan(r.sessions[0].start_s));
  EXPECT_EQ(r.sessions[0].end_s, a.end_s);
  EXPECT_EQ(r.sessions[1].start_s, a.end_s);
  EXPECT_EQ(r.sessions[1].end_s, 7.0);
  EXPECT_EQ(r.sessions[2].start_s, 7.0);
  EXPECT_TRUE(std::isnan(r.sessions[2].end_s));
  EXPECT_FALSE(ManifestEntry{}.has_range());
  EXPECT_EQ(r.sessions[1].label(), "a.h5 [0.3, 7) s");

  const std::string head = "allow_subject_overlap = true\n[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\nend_s = 5\n";
  expect_bad(head + "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='test'\nstart_s = 4.5\n",
             {":7", "'a.h5' is listed twice (also entry 1) with overlapping time ranges [start, 5) s (train) and [4.5, end) s (test)"});
  expect_bad(head + "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='test'\n",
             {"with overlapping time ranges [start, 5) s (train) and [start, end) s (test)"});
  expect_bad("[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\nstart_s = 3\nend_s = 2\n",
             {":1", "start_s = 3 is not before end_s = 2"});
  expect_bad("[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='train'\nstart_s = 'soon'\n",
             {":5", "'start_s' must be a number of seconds"});
  // Ranges that touch are disjoint ([0, 5) and [5, ...)).
  TempDir ok;
  core::write_text_file_atomic(ok.file("manifest.toml"), head + "[[sessions]]\nfile='a.h5'\nsubject='A'\nsplit='test'\nstart_s = 5\n");
  EXPECT_EQ(read_manifest(ok.path()).sessions.size(), 2u);
}

// read_entry_session keeps the frames of the entry's range, every group alike.
TEST(Manifest, EntrySessionHoldsTheFramesOfItsRange) {
  TempDir dir;
  testing::FixtureOptions o;
  o.frames = 120;  // 60 fps: 2 s
  const Session s = testing::make_fixture_session(o);
  write_session(dir.file("s.h5"), s);
  ManifestEntry e{"s.h5", dir.file("s.h5"), "S1", "val"};
  e.start_s = 0.5;
  e.end_s = 1.0;
  const Session r = read_entry_session(e);
  // The fixture's frame times are t / 60 (+1e-9 on every third): frames 30 .. 59.
  ASSERT_EQ(r.num_frames, 30);
  EXPECT_EQ(r.session, "S1_01@0.5-1s");
  EXPECT_EQ(r.time.front(), s.time[30]);
  EXPECT_EQ(r.markers_visible, std::vector<uint8_t>(s.markers_visible.begin() + 30 * 3, s.markers_visible.begin() + 60 * 3));
  EXPECT_EQ(r.truth_angles, std::vector<float>(s.truth_angles.begin() + 30 * 4, s.truth_angles.begin() + 60 * 4));
  EXPECT_EQ(r.fused_valid.size(), 30u);
  EXPECT_EQ(r.pred_filled.size(), 30u * 3);
  EXPECT_EQ(r.imu_q_WS.size(), 30u * 2 * 4);
  EXPECT_NO_THROW(validate_session(r, "slice"));
  e.start_s = 1.0;
  e.end_s = std::nan("");
  EXPECT_EQ(read_entry_session(e).num_frames, 60);
  e.start_s = 5.0;
  EXPECT_THAT(testing::error_of([&] { read_entry_session(e); }), HasSubstr("holds no frame of the session (120 frames"));
}

class ManifestSessions : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::FixtureOptions o;
    o.frames = 20;
    for (const char* subj : {"S1", "S2"}) {
      Session s = testing::make_fixture_session(o);
      s.subject = subj;
      s.session = std::string(subj) + "_01";
      write_session(dir_.file(s.session + ".h5"), s);
      m_.sessions.push_back({s.session + ".h5", dir_.file(s.session + ".h5"), subj,
                             subj == std::string("S1") ? "train" : "test"});
    }
    m_.path = dir_.file("manifest.toml");
  }
  TempDir dir_;
  Manifest m_;
};

TEST_F(ManifestSessions, ConsistentSessionsPass) { EXPECT_NO_THROW(check_manifest_sessions(m_)); }

TEST_F(ManifestSessions, MissingFileIsNamed) {
  m_.sessions.push_back({"S9_01.h5", dir_.file("S9_01.h5"), "S9", "val"});
  try {
    check_manifest_sessions(m_);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("S9_01.h5"));
    EXPECT_THAT(e.what(), HasSubstr("does not exist"));
  }
}

TEST_F(ManifestSessions, SubjectMismatchIsNamed) {
  m_.sessions[1].subject = "S7";
  try {
    check_manifest_sessions(m_);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("manifest says subject 'S7' but the file says 'S2'"));
  }
}

TEST_F(ManifestSessions, OtherMarkerOrJointLayoutIsNamed) {
  Session s = read_session(m_.sessions[1].path);
  s.marker_names[2] = "LRIF";
  write_session(m_.sessions[1].path, s);
  try {
    check_manifest_sessions(m_);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("S2_01.h5' has another marker layout"));
    EXPECT_THAT(e.what(), HasSubstr("name 2 is 'LRIF' instead of 'LTHF'"));
  }
  s.marker_names[2] = "LTHF";
  s.joint_names.pop_back();
  s.truth_angles.clear();
  s.truth_X_WH.clear();
  s.fused_angles.clear();
  s.fused_X_WH.clear();
  s.fused_valid.clear();
  s.fused_residual.clear();
  s.pred_angles.clear();
  s.pred_X_WH.clear();
  s.pred_filled.clear();
  write_session(m_.sessions[1].path, s);
  EXPECT_THROW(check_manifest_sessions(m_), core::InputError);
}

// for_each_session: a split's sessions in manifest order, each read once, checked against the
// manifest's first entry whatever the split.
TEST_F(ManifestSessions, ForEachSessionVisitsASplitInManifestOrder) {
  Session s3 = read_session(m_.sessions[1].path);
  s3.session = "S3_01";
  s3.subject = "S3";
  write_session(dir_.file("S3_01.h5"), s3);
  m_.sessions.push_back({"S3_01.h5", dir_.file("S3_01.h5"), "S3", "test"});
  m_.sessions[1].start_s = 0.1;  // frames 6.. of 20 at 60 fps
  std::vector<std::string> names;
  for_each_session(m_, "test", [&](const ManifestEntry& e, const Session& s) {
    names.push_back(e.file + ":" + s.session + ":" + std::to_string(s.num_frames));
    EXPECT_EQ(s.markers_p_W.size(), size_t(s.num_frames) * 3 * 3);
  });
  EXPECT_EQ(names, (std::vector<std::string>{"S2_01.h5:S2_01@0.1-s:14", "S3_01.h5:S3_01:20"}));
  // Attributes only: no arrays, the whole file and its own name (what a layout check needs).
  names.clear();
  SessionVisitOptions info;
  info.attributes_only = true;
  for_each_session(m_, "test", [&](const ManifestEntry& e, const Session& s) {
    names.push_back(e.file + ":" + s.session + ":" + std::to_string(s.num_frames));
    EXPECT_TRUE(s.markers_p_W.empty());
  }, info);
  EXPECT_EQ(names, (std::vector<std::string>{"S2_01.h5:S2_01:20", "S3_01.h5:S3_01:20"}));
  int visits = 0;
  for_each_session(m_, "val", [&](const ManifestEntry&, const Session&) { ++visits; });
  EXPECT_EQ(visits, 0);
}

TEST_F(ManifestSessions, ForEachSessionRefusesAnotherLayoutThanTheFirstEntry) {
  Session s = read_session(m_.sessions[1].path);
  s.marker_names[2] = "LRIF";
  write_session(m_.sessions[1].path, s);
  int visits = 0;
  const auto count = [&](const ManifestEntry&, const Session&) { ++visits; };
  EXPECT_NO_THROW(for_each_session(m_, "train", count));
  EXPECT_EQ(visits, 1);
  // The test split alone holds one layout, but not the manifest's (entry 1, S1_01.h5).
  for (const bool attributes_only : {false, true}) {
    SessionVisitOptions o;
    o.attributes_only = attributes_only;
    EXPECT_THAT(testing::error_of([&] { for_each_session(m_, "test", count, o); }),
                HasSubstr("manifest.toml: session 'S2_01.h5' has another marker layout than 'S1_01.h5': "
                          "attribute marker_names has name 2 is 'LRIF' instead of 'LTHF'"));
  }
  EXPECT_EQ(visits, 1);
}

TEST_F(ManifestSessions, ForEachSessionNamesAMissingFile) {
  m_.sessions.push_back({"S9_01.h5", dir_.file("S9_01.h5"), "S9", "val"});
  EXPECT_THAT(testing::error_of([&] { for_each_session(m_, "val", [](const ManifestEntry&, const Session&) {}); }),
              HasSubstr("session file 'S9_01.h5' (subject S9, split val) does not exist"));
}

TEST_F(ManifestSessions, BrokenSessionFileIsNamed) {
  core::write_text_file_atomic(m_.sessions[0].path, "not hdf5");
  try {
    check_manifest_sessions(m_);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(m_.sessions[0].path));
  }
}

}  // namespace
}  // namespace fingertrack::io
