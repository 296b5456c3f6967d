// `fingertrack motion import`: a session of another hand model becomes a motion file the
// simulator plays; bad input is a one-line error naming the file and the item.
#include <gmock/gmock.h>

#include "fingertrack/core/files.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;
using testing::TempDir;

// A fused session of the qualisys-glove13 model: fingers bending slowly.
void write_fused_session(const std::string& path) {
  const hand::HandModel m = hand::HandModel::load(testing::config_path("hand/qualisys-glove13.toml"));
  io::Session s;
  s.subject = "P1";
  s.session = "P1_01";
  s.hand = m.hand_side();
  s.source = io::SessionSource::kRecorded;
  s.marker_names = m.marker_names();
  s.joint_names = m.joint_names();
  s.hand_model = m.config_text();
  const int64_t T = 60;
  s.resize(T);
  const int J = m.num_dofs();
  s.fused_angles.assign(size_t(T * J), 0.0f);
  s.fused_X_WH.assign(size_t(T * 7), 0.0f);
  s.fused_valid.assign(size_t(T), 1);
  s.fused_residual.assign(size_t(T * 2), 0.0f);
  for (int64_t t = 0; t < T; ++t) {
    s.fused_X_WH[size_t(t * 7 + 3)] = 1.0f;
    for (int j = 0; j < J; ++j) {
      const hand::DofSpec& d = m.dofs()[size_t(j)];
      s.fused_angles[size_t(t * J + j)] = float(d.lower + (0.4 + 0.2 * std::sin(0.1 * t + j)) * (d.upper - d.lower));
    }
  }
  io::write_session(path, s);
}

std::string one_line(const std::string& out) { return out.substr(0, out.find('\n')); }

TEST(MotionCommand, ImportsASessionOfAnotherModelAndRefusesBadInput) {
  TempDir dir;
  write_fused_session(dir.file("take.h5"));
  const std::string hand = " --hand " + testing::config_path("hand/pavllo2018.toml");
  testing::CommandResult r = run_cli("motion import " + dir.file("take.h5") + hand + " --out " + dir.file("m.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("60 frames"));
  const io::MotionClip clip = io::read_motion_file(dir.file("m.h5"));
  EXPECT_EQ(clip.num_frames, 60);
  EXPECT_EQ(clip.num_joints(), 26);

  // An unknown bone in the correspondence.
  core::write_text_file_atomic(dir.file("bones.toml"), "[bones]\nhand = \"hand\"\nindx1 = \"index1\"\n");
  r = run_cli("motion import " + dir.file("take.h5") + hand + " --bones " + dir.file("bones.toml") + " --out " +
              dir.file("m2.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(one_line(r.output), HasSubstr(dir.file("bones.toml")));
  EXPECT_THAT(one_line(r.output), HasSubstr("'indx1' is not a bone"));
  EXPECT_FALSE(core::path_exists(dir.file("m2.h5")));

  // A BVH without the mapped joints.
  core::write_text_file_atomic(dir.file("take.bvh"),
                         "HIERARCHY\nROOT LeftHand\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
                         "  JOINT LeftHandIndex1\n  {\n    OFFSET 10 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
                         "    End Site\n    {\n      OFFSET 3 0 0\n    }\n  }\n}\nMOTION\nFrames: 2\n"
                         "Frame Time: 0.1\n0 0 0 0 0 0\n0 0 0 0 0 10\n");
  core::write_text_file_atomic(dir.file("bvh_bones.toml"), "[bones]\nhand = \"LeftHand\"\nindex1 = \"LeftHandIndex1\"\n"
                                                     "middle1 = \"LeftHandMiddle1\"\n");
  r = run_cli("motion import " + dir.file("take.bvh") + hand + " --bones " + dir.file("bvh_bones.toml") +
              " --out " + dir.file("m3.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(one_line(r.output), HasSubstr(dir.file("bvh_bones.toml")));
  EXPECT_THAT(one_line(r.output), HasSubstr("'LeftHandMiddle1' is not in " + dir.file("take.bvh")));

  // A motion file of another DoF set in a simulator config.
  io::MotionClip other;
  other.fps = 60;
  other.hand = "left";
  other.joint_names = {"index1.x"};
  other.num_frames = 1;
  other.angles = {0.0f};
  io::write_motion_file(dir.file("other.h5"), other);
  std::string config = core::read_text_file(testing::config_path("sim/default.toml"));
  config.replace(config.find("\"../hand/"), 9, "\"" + testing::config_path("hand/"));
  config.replace(config.find("\"gestures.toml\""), 15, "\"" + testing::config_path("sim/gestures.toml") + "\"");
  config += "\n[[motion.sources]]\nkind = \"file\"\npath = \"" + dir.file("other.h5") + "\"\n";
  core::write_text_file_atomic(dir.file("sim.toml"), config);
  r = run_cli("simulate --config " + dir.file("sim.toml") + " --out " + dir.file("data") + " --minutes 0.1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(one_line(r.output), HasSubstr(dir.file("other.h5")));
  EXPECT_THAT(one_line(r.output), HasSubstr("no DoF 'index1.y'"));
}

}  // namespace
}  // namespace fingertrack
