#include "fingertrack/learn/dataset.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/alignment.h"
#include "fingertrack/core/files.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::SynthOptions;
using testing::TempDir;

DataOptions truth() {
  DataOptions d;
  d.targets = TargetSource::kTruth;
  return d;
}

TEST(Dataset, LoadsUsableFramesOfTrainAndVal) {
  TempDir dir;
  const std::string manifest = testing::write_small_dataset(dir.path());
  const TrainingSet ds = load_training_set(dir.path(), DataOptions{});  // the folder form, fused targets
  EXPECT_EQ(ds.name, "synthetic");
  EXPECT_EQ(ds.num_markers(), 9);
  EXPECT_EQ(ds.num_joints(), 26);
  EXPECT_EQ(ds.alignment_markers.size(), 3u);
  ASSERT_EQ(ds.sessions.size(), 4u);
  int64_t train = 0, val = 0;
  for (const SessionUsage& u : ds.sessions) {
    if (u.split == "test") {
      EXPECT_EQ(u.used, 0);  // test sessions are only checked
      continue;
    }
    EXPECT_EQ(u.used + u.occluded + u.invalid + u.bad_target + u.bad_alignment, u.frames) << u.name;
    EXPECT_GT(u.occluded, 0) << u.name;
    // Every 25th of 300 frames is not valid; those also occluded count as occluded.
    EXPECT_LE(u.invalid, 12) << u.name;
    EXPECT_GE(u.invalid, 6) << u.name;
    (u.split == "train" ? train : val) += u.used;
  }
  EXPECT_EQ(ds.train.frames, train);
  EXPECT_EQ(ds.val.frames, val);
  EXPECT_EQ(ds.train.markers_O.size(), size_t(train * 27));
  EXPECT_EQ(ds.train.angles.size(), size_t(train * 26));
  for (float v : ds.train.markers_O) ASSERT_TRUE(std::isfinite(v));
  // Recorded visibility covers every frame of the train sessions.
  int64_t pattern_frames = 0;
  for (const VisibilityPattern& p : ds.train_visibility) pattern_frames += p.frames;
  EXPECT_EQ(pattern_frames, 600);
  EXPECT_GT(ds.train_visibility.size(), 1u);
  EXPECT_NE(ds.describe().find("S3_3"), std::string::npos);
}

TEST(Dataset, MarkersAreInObjectSpaceAlignedOnTheAlignmentMarkers) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  const TrainingSet ds = load_training_set(dir.path() + "/manifest.toml", truth());
  // Rigid FK: the alignment markers sit on the template exactly, wherever the wrist was.
  for (int64_t t = 0; t < ds.train.frames; t += 37) {
    for (int a : ds.alignment_markers)
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(ds.train.markers_O[size_t(t * 27 + 3 * a + k)], ds.template_H(k, a), 1e-5);
  }
  // The angles are the truth of the frame: all within the model's limits.
  const hand::HandModel& model = testing::reference_hand();
  for (int64_t t = 0; t < ds.train.frames; t += 50)
    for (int j = 0; j < 26; ++j) {
      EXPECT_GE(ds.train.angles[size_t(t * 26 + j)], model.lower_limits()[j] - 1e-5);
      EXPECT_LE(ds.train.angles[size_t(t * 26 + j)], model.upper_limits()[j] + 1e-5);
    }
}

TEST(Dataset, TruthTargetsIgnoreFusedValidity) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  const TrainingSet fused = load_training_set(dir.path(), DataOptions{});
  const TrainingSet tr = load_training_set(dir.path(), truth());
  EXPECT_GT(tr.train.frames, fused.train.frames);
  for (const SessionUsage& u : tr.sessions) EXPECT_EQ(u.invalid, 0);
}

TEST(Dataset, StrideKeepsEveryNthUsableFrame) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  DataOptions d = truth();
  const TrainingSet all = load_training_set(dir.path(), d);
  d.stride = 3;
  const TrainingSet third = load_training_set(dir.path(), d);
  int64_t expected = 0;
  for (const SessionUsage& u : all.sessions)
    if (u.split == "train") expected += (u.used + 2) / 3;
  EXPECT_EQ(third.train.frames, expected);
}

TEST(Dataset, MissingFusedGroupNamesTheSession) {
  TempDir dir;
  SynthOptions no_fused;
  no_fused.fused = false;
  testing::write_synth_dataset(dir.path(), {{"S1", "train", {}}, {"S2", "val", no_fused}});
  const std::string msg = error_of([&] { load_training_set(dir.path(), DataOptions{}); });
  EXPECT_NE(msg.find("S2_2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("/fused"), std::string::npos) << msg;
  EXPECT_NO_THROW(load_training_set(dir.path(), truth()));  // the fallback for simulated data
}

TEST(Dataset, HandModelFromTheConfigWhenSessionsCarryNone) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  for (const char* f : {"S1_1.h5", "S2_2.h5"}) {
    io::Session s = io::read_session(dir.file(f));
    s.hand_model.clear();
    io::write_session(dir.file(f), s);
  }
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("data.hand_model"), std::string::npos) << msg;
  DataOptions d = truth();
  d.hand_model = testing::config_path("hand/pavllo2018.toml");
  const TrainingSet ds = load_training_set(dir.path(), d);
  EXPECT_EQ(ds.hand_model_text, testing::reference_hand().config_text());
  EXPECT_EQ(ds.alignment_markers, testing::reference_hand().alignment_markers());
}

TEST(Dataset, MissingSessionFileIsNamed) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  std::filesystem::remove(dir.file("S3_3.h5"));
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("S3_3.h5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
}

TEST(Dataset, EmptySplitIsAnError) {
  TempDir dir;
  testing::write_synth_dataset(dir.path(), {{"S1", "train", {}}, {"S4", "test", {}}});
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("val split is empty"), std::string::npos) << msg;
}

TEST(Dataset, SubjectInTrainAndTestIsAnErrorUnlessAllowed) {
  TempDir a, b;
  testing::write_synth_dataset(a.path(), {{"S1", "train", {}}, {"S2", "val", {}}, {"S1", "test", {}}});
  const std::string msg = error_of([&] { load_training_set(a.path(), truth()); });
  EXPECT_NE(msg.find("S1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("allow_subject_overlap"), std::string::npos) << msg;
  testing::write_synth_dataset(b.path(), {{"S1", "train", {}}, {"S2", "val", {}}, {"S1", "test", {}}},
                               /*allow_subject_overlap=*/true);
  EXPECT_NO_THROW(load_training_set(b.path(), truth()));
}

TEST(Dataset, ASessionInTwoSplitsIsAnError) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  core::write_text_file_atomic(dir.file("manifest.toml"),
                         "name = \"dup\"\n[[sessions]]\nfile = \"S1_1.h5\"\nsubject = \"S1\"\n"
                         "split = \"train\"\n[[sessions]]\nfile = \"S1_1.h5\"\nsubject = \"S1\"\n"
                         "split = \"val\"\n");
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("S1_1.h5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("listed twice"), std::string::npos) << msg;
}

// dataset split --by time: one file's first 3 s in train, the rest in val (start_s / end_s).
TEST(Dataset, EntriesWithATimeRangeUseOnlyItsFrames) {
  TempDir dir;
  testing::write_small_dataset(dir.path());  // 300 frames at 60 fps = 5 s per session
  core::write_text_file_atomic(dir.file("by_time.toml"),
                         "name = \"by time\"\nallow_subject_overlap = true\n"
                         "[[sessions]]\nfile = \"S1_1.h5\"\nsubject = \"S1\"\nsplit = \"train\"\nend_s = 3.0\n"
                         "[[sessions]]\nfile = \"S1_1.h5\"\nsubject = \"S1\"\nsplit = \"val\"\nstart_s = 3.0\n");
  const TrainingSet whole = load_training_set(dir.path(), truth());
  const TrainingSet ds = load_training_set(dir.file("by_time.toml"), truth());
  ASSERT_EQ(ds.sessions.size(), 2u);
  EXPECT_EQ(ds.sessions[0].frames, 180);
  EXPECT_EQ(ds.sessions[1].frames, 120);
  EXPECT_EQ(ds.sessions[0].name, "S1_1@-3s");
  EXPECT_EQ(ds.sessions[1].name, "S1_1@3-s");
  // The pieces together use the frames the whole session uses, each once.
  EXPECT_EQ(ds.train.frames + ds.val.frames, whole.sessions[0].used);
}

TEST(Dataset, DifferentLayoutNamesTheOddSession) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  // Rewrite the val session with a renamed marker.
  io::Session s = io::read_session(dir.file("S3_3.h5"));
  s.marker_names[4] = "EXTRA";
  io::write_session(dir.file("S3_3.h5"), s);
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("S3_3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("session 'S3_3.h5' has another marker layout than 'S1_1.h5'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("EXTRA"), std::string::npos) << msg;
}

TEST(Dataset, DifferentJointLayoutInATestSessionIsCaught) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  io::Session s = io::read_session(dir.file("S4_4.h5"));
  s.joint_names[0] = "index1.w";
  io::write_session(dir.file("S4_4.h5"), s);
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("S4_4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("joint layout"), std::string::npos) << msg;
}

TEST(Dataset, NoUsableFramesSaysWhy) {
  TempDir dir;
  SynthOptions always;
  always.occlusion_rate = 1.0;  // one marker hidden in every frame
  testing::write_synth_dataset(dir.path(), {{"S1", "train", {}}, {"S2", "val", always}});
  const std::string msg = error_of([&] { load_training_set(dir.path(), truth()); });
  EXPECT_NE(msg.find("no usable frames in the val split"), std::string::npos) << msg;
  EXPECT_NE(msg.find("300 with missing markers"), std::string::npos) << msg;
}

TEST(Dataset, MakeDatasetFromMemoryMatchesFiles) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  const TrainingSet files = load_training_set(dir.path(), truth());
  const io::Session a = io::read_session(dir.file("S1_1.h5")), b = io::read_session(dir.file("S2_2.h5")),
                c = io::read_session(dir.file("S3_3.h5"));
  const TrainingSet mem = make_training_set({&a, &b, &c}, {"train", "train", "val"}, truth(), "memory");
  EXPECT_EQ(mem.train.markers_O, files.train.markers_O);
  EXPECT_EQ(mem.val.angles, files.val.angles);
  EXPECT_NE(error_of([&] { make_training_set({&a}, {"train"}, truth(), "memory"); }).find("val split is empty"),
            std::string::npos);
}

TEST(Dataset, FingerprintChangesWithTheData) {
  TempDir dir;
  testing::write_small_dataset(dir.path());
  const TrainingSet a = load_training_set(dir.path(), truth());
  EXPECT_EQ(a.fingerprint(), load_training_set(dir.path(), truth()).fingerprint());
  DataOptions d = truth();
  d.stride = 2;
  EXPECT_NE(a.fingerprint(), load_training_set(dir.path(), d).fingerprint());
}

}  // namespace
}  // namespace fingertrack::learn
