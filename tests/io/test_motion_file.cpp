// Motion files: round trip, validation, bad input named by file and item, atomic writes.
#include <gmock/gmock.h>

#include <cmath>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

using ::testing::HasSubstr;
using testing::error_of;
using testing::TempDir;

MotionClip make_clip() {
  MotionClip c;
  c.source = "test: sine";
  c.fps = 120;
  c.hand = "right";
  c.joint_names = {"index1.x", "index1.z", "index2.x"};
  c.num_frames = 50;
  for (int t = 0; t < 50; ++t)
    for (int j = 0; j < 3; ++j) c.angles.push_back(0.1f * float(j + 1) * std::sin(0.1f * float(t)));
  return c;
}

TEST(MotionFile, RoundTripKeepsEverythingAndDerivesTimeFromFps) {
  TempDir dir;
  const MotionClip c = make_clip();
  write_motion_file(dir.file("m.h5"), c);
  const MotionClip r = read_motion_file(dir.file("m.h5"));
  EXPECT_EQ(r.source, c.source);
  EXPECT_EQ(r.fps, c.fps);
  EXPECT_EQ(r.hand, c.hand);
  EXPECT_EQ(r.joint_names, c.joint_names);
  EXPECT_EQ(r.num_frames, c.num_frames);
  EXPECT_EQ(r.angles, c.angles);
  ASSERT_EQ(r.time.size(), 50u);
  EXPECT_DOUBLE_EQ(r.time[12], 12.0 / 120.0);
}

TEST(MotionFile, InvalidClipsAreRefusedNamingTheItem) {
  TempDir dir;
  const std::string path = dir.file("bad.h5");
  auto expect_bad = [&](MotionClip c, const std::string& item) {
    const std::string msg = error_of([&] { write_motion_file(path, c); });
    EXPECT_THAT(msg, HasSubstr(path));
    EXPECT_THAT(msg, HasSubstr(item));
    EXPECT_FALSE(core::path_exists(path)) << "an invalid clip was written";
  };
  MotionClip c = make_clip();
  c.fps = 0;
  expect_bad(c, "fps");
  c = make_clip();
  c.hand = "both";
  expect_bad(c, "hand");
  c = make_clip();
  c.joint_names[2] = "index1.x";
  expect_bad(c, "appears twice");
  c = make_clip();
  c.angles.pop_back();
  expect_bad(c, "/angles");
  c = make_clip();
  c.angles[7] = NAN;
  expect_bad(c, "frame 2 DoF index1.z");
  c = make_clip();
  c.time.assign(50, 0.0);
  expect_bad(c, "/time");
}

TEST(MotionFile, OtherFilesAreOneLineInputErrors) {
  TempDir dir;
  EXPECT_THAT(error_of([&] { read_motion_file(dir.file("none.h5")); }), HasSubstr("not found"));
  core::write_text_file_atomic(dir.file("text.h5"), "hello\n");
  EXPECT_THAT(error_of([&] { read_motion_file(dir.file("text.h5")); }), HasSubstr("not an HDF5 file"));
  // A session file is HDF5 but not a motion file.
  Session s;
  s.subject = "S1";
  s.session = "S1_01";
  s.marker_names = {"a"};
  s.resize(3);
  write_session(dir.file("session.h5"), s);
  const std::string msg = error_of([&] { read_motion_file(dir.file("session.h5")); });
  EXPECT_THAT(msg, HasSubstr(dir.file("session.h5")));
  EXPECT_THAT(msg, HasSubstr("fingertrack-motion"));
  EXPECT_EQ(msg.find('\n'), std::string::npos);
}

TEST(MotionFile, ColumnsOfTheModelsDofsAndAnotherDofSetIsNamed) {
  const MotionClip c = make_clip();
  EXPECT_EQ(motion_joint_columns(c, {"index2.x", "index1.x", "index1.z"}, "m.h5"), (std::vector<int>{2, 0, 1}));
  std::string msg = error_of([&] { motion_joint_columns(c, {"index1.x", "index1.z", "index3.x"}, "m.h5"); });
  EXPECT_THAT(msg, HasSubstr("m.h5"));
  EXPECT_THAT(msg, HasSubstr("'index3.x'"));
  msg = error_of([&] { motion_joint_columns(c, {"index1.x", "index1.z"}, "m.h5"); });
  EXPECT_THAT(msg, HasSubstr("'index2.x' is not in the hand model"));
}

TEST(MotionFile, AFailedWriteLeavesTheOldFile) {
  TempDir dir;
  const std::string path = dir.file("m.h5");
  write_motion_file(path, make_clip());
  MotionClip bad = make_clip();
  bad.hand = "";
  EXPECT_THROW(write_motion_file(path, bad), core::InputError);
  EXPECT_EQ(read_motion_file(path).num_frames, 50);
}

}  // namespace
}  // namespace fingertrack::io
