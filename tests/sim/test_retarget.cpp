// Retargeting by geometry: BVHs with arbitrary rest rotations, Euler wrap, other units and
// the other hand come back to the angles they were built from; sessions of another model;
// bad input; motion files as simulator sources.
#include <gmock/gmock.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/sim/clip_player.h"
#include "fingertrack/sim/replay.h"
#include "fingertrack/sim/retarget.h"
#include "fingertrack/sim/simulator.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

using ::testing::HasSubstr;
using fingertrack::testing::error_of;
using fingertrack::testing::TempDir;

hand::HandModel pavllo() { return hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml")); }
hand::HandModel qualisys() { return hand::HandModel::load(fingertrack::testing::config_path("hand/qualisys-glove13.toml")); }

// Known angles: smooth, every DoF in 30..80 % of its range (fingers bent enough that the
// chain tells the twist), no clamps.
std::vector<double> known_angles(const hand::HandModel& m, int64_t T) {
  const int J = m.num_dofs();
  std::vector<double> q(static_cast<size_t>(T * J));
  for (int64_t t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) {
      const hand::DofSpec& d = m.dofs()[size_t(j)];
      const double u = 0.55 + 0.25 * std::sin(0.07 * double(t) * (1.0 + 0.13 * j) + 0.9 * j);
      q[size_t(t * J + j)] = d.lower + u * (d.upper - d.lower);
    }
  return q;
}

bool is_leaf(const hand::HandModel& m, int b) {
  for (const hand::BoneSpec& x : m.bones())
    if (x.parent == b) return false;
  return true;
}

// How bvh_of lays out the skeleton. bones_along_x: every joint frame below the root has its
// bone (the segment to its child) along local +X, rolled by a joint-dependent angle, as
// game-engine exports have; zero_length_tips: the End Sites have OFFSET 0 0 0.
struct BvhStyle {
  bool bones_along_x = false;
  bool zero_length_tips = false;
};

// A BVH skeleton of the model in which every joint frame is the model's bone frame times an
// arbitrary constant rotation Q_b, chosen so that each joint's first channel sits at 180 deg
// (it wraps +-180 as the joint moves); channel orders vary per joint; tips are End Sites.
io::GloveRecording bvh_of(const hand::HandModel& m, const std::vector<double>& q, int64_t T, BvhStyle style = {}) {
  const std::vector<io::BvhChannel> rot{io::BvhChannel::kXrotation, io::BvhChannel::kYrotation, io::BvhChannel::kZrotation};
  const int orders[6][3] = {{2, 0, 1}, {0, 1, 2}, {1, 2, 0}, {2, 1, 0}, {0, 2, 1}, {1, 0, 2}};
  io::GloveRecording g;
  g.source = "built.bvh";
  g.frame_time_s = 1.0 / 60.0;
  std::vector<int> joint_of(size_t(m.num_bones()), -1);
  std::vector<Eigen::Matrix3d> Q(static_cast<size_t>(m.num_bones()));
  for (int b = 0; b < m.num_bones(); ++b) {
    const hand::BoneSpec& bs = m.bones()[size_t(b)];
    if (is_leaf(m, b)) {
      io::GloveJoint& pj = g.joints[size_t(joint_of[size_t(bs.parent)])];
      pj.end_sites_P.push_back(style.zero_length_tips ? Eigen::Vector3d::Zero()
                                                      : Eigen::Vector3d(Q[size_t(bs.parent)].transpose() * bs.offset_P));
      continue;
    }
    io::GloveJoint j;
    j.name = "J_" + bs.name;
    j.parent = bs.parent < 0 ? -1 : joint_of[size_t(bs.parent)];
    const int* o = orders[b % 6];
    if (bs.parent < 0) {
      j.channels = {io::BvhChannel::kXposition, io::BvhChannel::kYposition, io::BvhChannel::kZposition};
      Q[size_t(b)] = core::exp_so3(Eigen::Vector3d(1.1, -2.0, 0.7));
    } else {
      const Eigen::Vector3d e(180.0 * core::kRadPerDeg, (25.0 + 5 * (b % 4)) * core::kRadPerDeg, (-40.0 + 7 * b) * core::kRadPerDeg);
      const Eigen::Matrix3d W = core::euler_to_matrix(e, core::euler_order_from_axes(o[0], o[1], o[2]));
      Q[size_t(b)] = bs.R_PB_rest.toRotationMatrix().transpose() * Q[size_t(bs.parent)] * W;
      // Local +X onto the model bone's z (distal), rolled about it.
      if (style.bones_along_x) Q[size_t(b)] = core::axis_rotation(2, 0.3 * b + 0.2) * core::axis_rotation(1, -core::kPi / 2);
      j.offset_P = Q[size_t(bs.parent)].transpose() * bs.offset_P;
    }
    for (int k = 0; k < 3; ++k) j.channels.push_back(rot[size_t(o[k])]);
    joint_of[size_t(b)] = g.num_joints();
    g.joints.push_back(j);
  }
  g.resize(T);
  hand::HandData d = m.make_data();
  const int J = m.num_dofs();
  for (int64_t t = 0; t < T; ++t) {
    Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
    X_WH.linear() = core::exp_so3(Eigen::Vector3d(0.3 * std::sin(0.05 * t), 2.0 + 0.01 * t, -0.4));
    X_WH.translation() = Eigen::Vector3d(0.1 * t / T, 1.0, -0.2);
    m.forward_kinematics(X_WH, q.data() + t * J, &d);
    for (int b = 0; b < m.num_bones(); ++b) {
      const int j = joint_of[size_t(b)];
      if (j < 0) continue;
      const int p = m.bones()[size_t(b)].parent;
      const Eigen::Matrix3d G = d.X_WB[size_t(b)].linear() * Q[size_t(b)];
      Eigen::Matrix3d L = G;
      Eigen::Vector3d tr = d.X_WB[size_t(b)].translation();
      if (p >= 0) {
        const Eigen::Matrix3d Gp = d.X_WB[size_t(p)].linear() * Q[size_t(p)];
        L = Gp.transpose() * G;
        tr = g.joints[size_t(j)].offset_P;
      }
      Eigen::Quaterniond qq(L);
      if (qq.w() < 0) qq.coeffs() *= -1.0;
      double* qo = g.q_PJ.data() + (size_t(t) * size_t(g.num_joints()) + size_t(j)) * 4;
      core::quat_to_wxyz(qq, qo);
      double* po = g.p_PJ.data() + (size_t(t) * size_t(g.num_joints()) + size_t(j)) * 3;
      for (int k = 0; k < 3; ++k) po[k] = tr[k];
    }
  }
  return g;
}

// The BVH through the world's mirror x -> -x: a hand of the other chirality.
io::GloveRecording mirrored(io::GloveRecording g) {
  for (io::GloveJoint& j : g.joints) {
    j.offset_P.x() *= -1;
    for (auto& e : j.end_sites_P) e.x() *= -1;
  }
  for (size_t i = 0; i < g.p_PJ.size(); i += 3) g.p_PJ[i] *= -1;
  for (size_t i = 0; i < g.q_PJ.size(); i += 4) {
    g.q_PJ[i + 2] *= -1;
    g.q_PJ[i + 3] *= -1;
  }
  return g;
}

BoneCorrespondence bvh_bones(const hand::HandModel& m) {
  BoneCorrespondence c;
  c.source = "bones.toml";
  for (int b = 0; b < m.num_bones(); ++b) {
    const hand::BoneSpec& bs = m.bones()[size_t(b)];
    c.bones[bs.name] = is_leaf(m, b) ? "J_" + m.bones()[size_t(bs.parent)].name + "/end" : "J_" + bs.name;
  }
  return c;
}

double max_error_deg(const io::MotionClip& clip, const std::vector<double>& q, const hand::HandModel& m, std::string* worst) {
  double e = 0;
  const int J = m.num_dofs();
  for (int64_t t = 0; t < clip.num_frames; ++t)
    for (int j = 0; j < J; ++j) {
      const double d = std::abs(clip.angles[size_t(t * J + j)] - q[size_t(t * J + j)]) * core::kDegPerRad;
      if (d > e) {
        e = d;
        *worst = m.dofs()[size_t(j)].name + " frame " + std::to_string(t);
      }
    }
  return e;
}

TEST(Retarget, BvhWithRestRotationsAndEulerWrapComesBackWithinHalfADegree) {
  const hand::HandModel m = pavllo();
  const int64_t T = 120;
  const std::vector<double> q = known_angles(m, T);
  // Through the BVH text (channel values in each joint's order, degrees), read back in
  // another length unit: only directions matter.
  io::BvhWriteOptions wo;
  wo.decimals = 6;
  const std::string text = io::bvh_to_string(bvh_of(m, q, T), wo);
  io::BvhReadOptions ro;
  ro.metres_per_unit = 0.0254;
  const io::GloveRecording g = io::bvh_from_string(text, "built.bvh", ro);
  // The file does wrap: some channel jumps by more than 300 deg between frames.
  const AngleTable table = angle_table_from_glove(g);
  double jump = 0;
  for (int64_t t = 1; t < table.num_frames; ++t)
    for (size_t c = 0; c < table.columns.size(); ++c)
      jump = std::max(jump, std::abs(table.values_deg[size_t(t) * table.columns.size() + c] -
                                     table.values_deg[size_t(t - 1) * table.columns.size() + c]));
  EXPECT_GT(jump, 300.0);

  RetargetSummary s;
  const io::MotionClip clip = retarget(source_motion_from_glove(g), bvh_bones(m), m, {}, &s);
  ASSERT_EQ(clip.num_frames, T);
  EXPECT_EQ(clip.joint_names, m.joint_names());
  std::string worst;
  EXPECT_LT(max_error_deg(clip, q, m, &worst), 0.5) << worst;
  EXPECT_EQ(s.clamped_values, 0);
  EXPECT_FALSE(s.mirrored);
  EXPECT_TRUE(s.unobserved_dofs.empty());
  EXPECT_LT(s.max_direction_error_deg, 0.05);
}

void write_bones(const BoneCorrespondence& c, const std::string& path) {
  std::string t = c.hand.empty() ? "" : "hand = \"" + c.hand + "\"\n";
  t += "[bones]\n";
  for (const auto& [bone, joint] : c.bones) t += bone + " = \"" + joint + "\"\n";
  core::write_text_file_atomic(path, t);
}

TEST(Retarget, ZeroLengthEndSitesTakeTheJointsOwnRotation) {
  // A game-engine style export: bones along local X, rest rotations in the channels, End
  // Sites of zero length. The tips then say nothing by their offset; their joint's own
  // rotation gives the DIPs and the thumb IP.
  TempDir dir;
  const hand::HandModel m = pavllo();
  const int64_t T = 90;
  const std::vector<double> q = known_angles(m, T);
  BvhStyle style;
  style.bones_along_x = true;
  style.zero_length_tips = true;
  io::BvhWriteOptions wo;
  wo.decimals = 6;
  core::write_text_file_atomic(dir.file("engine.bvh"), io::bvh_to_string(bvh_of(m, q, T, style), wo));
  write_bones(bvh_bones(m), dir.file("bones.toml"));
  MotionImportOptions o;
  o.input = dir.file("engine.bvh");
  o.hand_model_path = fingertrack::testing::config_path("hand/pavllo2018.toml");
  o.bones_path = dir.file("bones.toml");
  o.output = dir.file("motion.h5");
  const MotionImportSummary s = import_motion(o);
  std::printf("engine-style: rms %.3f deg, worst segment %s %.3f deg\n", s.retarget.rms_direction_error_deg,
              s.retarget.worst_segment.c_str(), s.retarget.worst_segment_rms_deg);
  EXPECT_EQ(s.zero_length_end_sites.size(), 5u);
  EXPECT_LT(s.retarget.rms_direction_error_deg, 0.1);
  EXPECT_LT(s.retarget.worst_segment_rms_deg, 0.1);
  const io::MotionClip clip = io::read_motion_file(o.output);
  std::string worst;
  EXPECT_LT(max_error_deg(clip, q, m, &worst), 0.5) << worst;
  const int J = m.num_dofs();
  for (const char* dof : {"index3.y", "pinky3.y", "thumb3.x"}) {  // bent, not left at 0
    const int j = m.dof_index(dof);
    double lo = 1e9;
    for (int64_t t = 0; t < T; ++t) lo = std::min(lo, double(clip.angles[size_t(t * J + j)]));
    EXPECT_GT(lo * core::kDegPerRad, 5.0) << dof;
  }

  // The same zero-length tips on a skeleton whose bones do not run along the joints' frames
  // (arbitrary rest rotations): the tips cannot be placed, the fit is poor, and the import is
  // refused in one line naming the file; nothing is written.
  core::write_text_file_atomic(dir.file("odd.bvh"), io::bvh_to_string(bvh_of(m, q, T, {false, true}), wo));
  BoneCorrespondence right = bvh_bones(m);
  right.hand = "right";  // the garbled tips hide the side the fingers bend to
  write_bones(right, dir.file("bones.toml"));
  o.input = dir.file("odd.bvh");
  o.output = dir.file("odd.h5");
  {
    MotionImportOptions probe = o;
    probe.max_rms_direction_error_deg = 180;
    probe.output = dir.file("probe.h5");
    const MotionImportSummary ps = import_motion(probe);
    const io::MotionClip pc = io::read_motion_file(probe.output);
    std::string w;
    const double e = max_error_deg(pc, q, m, &w);
    std::printf("odd skeleton: rms %.2f deg, worst segment %s %.2f deg; angles off by up to %.1f deg (%s)\n",
                ps.retarget.rms_direction_error_deg, ps.retarget.worst_segment.c_str(),
                ps.retarget.worst_segment_rms_deg, e, w.c_str());
    EXPECT_GT(e, 20.0);  // what the refusal below keeps out
  }
  const std::string msg = error_of([&] { import_motion(o); });
  EXPECT_THAT(msg, HasSubstr(dir.file("odd.bvh") + ": the model's segments cannot follow the recording's"));
  EXPECT_THAT(msg, HasSubstr("5 End Sites have zero length"));
  std::printf("%s\n", msg.c_str());  // the measured fit, for the record
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_FALSE(std::filesystem::exists(o.output));
  // Allowed explicitly, it is written.
  o.max_rms_direction_error_deg = 90;
  EXPECT_NO_THROW(import_motion(o));
  o.max_rms_direction_error_deg = 0;
  EXPECT_THAT(error_of([&] { import_motion(o); }), HasSubstr("--max-direction-error-deg"));
}

TEST(Retarget, TheMirroredBvhIsALeftHandAndComesBackMirrored) {
  const hand::HandModel m = pavllo();
  const int64_t T = 80;
  const std::vector<double> q = known_angles(m, T);
  const io::GloveRecording g = mirrored(bvh_of(m, q, T));
  RetargetSummary s;
  const io::MotionClip clip = retarget(source_motion_from_glove(g), bvh_bones(m), m, {}, &s);
  EXPECT_TRUE(s.mirrored);
  EXPECT_EQ(s.source_chirality, -1);  // told from the motion: the fingers flex to the palm
  std::string worst;
  EXPECT_LT(max_error_deg(clip, q, m, &worst), 0.5) << worst;
  // Saying the wrong hand is obeyed: then it is not mirrored, and the angles are wrong.
  BoneCorrespondence c = bvh_bones(m);
  c.hand = "right";
  RetargetSummary s2;
  const io::MotionClip wrong = retarget(source_motion_from_glove(g), c, m, {}, &s2);
  EXPECT_FALSE(s2.mirrored);
  EXPECT_GT(max_error_deg(wrong, q, m, &worst), 5.0);
}

io::Session session_of(const hand::HandModel& m, const std::vector<double>& q, int64_t T) {
  io::Session s;
  s.subject = "P1";
  s.session = "P1_01";
  s.hand = m.hand_side();
  s.source = io::SessionSource::kRecorded;
  s.marker_names = m.marker_names();
  s.joint_names = m.joint_names();
  s.hand_model = m.config_text();
  s.resize(T);
  const int J = m.num_dofs();
  s.fused_angles.assign(size_t(T * J), 0.0f);
  s.fused_X_WH.assign(size_t(T * 7), 0.0f);
  s.fused_valid.assign(size_t(T), 1);
  s.fused_residual.assign(size_t(T * 2), 0.0f);
  for (int64_t t = 0; t < T; ++t) {
    s.fused_X_WH[size_t(t * 7 + 3)] = 1.0f;
    for (int j = 0; j < J; ++j) s.fused_angles[size_t(t * J + j)] = float(q[size_t(t * J + j)]);
  }
  for (int64_t t = 10; t < 15; ++t) {  // a gap the fusion could not solve
    s.fused_valid[size_t(t)] = 0;
    for (int j = 0; j < J; ++j) s.fused_angles[size_t(t * J + j)] = NAN;
  }
  return s;
}

TEST(Retarget, AFusedSessionOfAnotherLayoutGoesOntoThePavlloModel) {
  TempDir dir;
  const hand::HandModel src = qualisys();
  const int64_t T = 90;
  const std::vector<double> q = known_angles(src, T);
  io::write_session(dir.file("fused.h5"), session_of(src, q, T));
  MotionImportOptions o;
  o.input = dir.file("fused.h5");
  o.hand_model_path = fingertrack::testing::config_path("hand/pavllo2018.toml");
  o.output = dir.file("motion.h5");
  const MotionImportSummary s = import_motion(o);
  EXPECT_EQ(s.kind, "session");
  EXPECT_EQ(s.retarget.frames, T - 5);  // invalid frames left out
  EXPECT_FALSE(s.retarget.mirrored);    // both right-chirality geometries, whatever the labels say
  const io::MotionClip clip = io::read_motion_file(o.output);
  const hand::HandModel m = pavllo();
  EXPECT_EQ(clip.joint_names, m.joint_names());
  EXPECT_EQ(clip.hand, m.hand_side());
  ASSERT_EQ(clip.num_frames, T - 5);
  EXPECT_NEAR(clip.time[10] - clip.time[9], 6.0 / 60.0, 1e-9);  // the gap stays in /time
  const int J = m.num_dofs();
  double worst = 0;
  for (int64_t k = 0; k < clip.num_frames; ++k) {
    const int64_t t = k < 10 ? k : k + 5;
    for (int j = 0; j < J; ++j) {
      const int sj = src.dof_index(m.dofs()[size_t(j)].name);
      worst = std::max(worst, std::abs(clip.angles[size_t(k * J + j)] - q[size_t(t * J + sj)]) * core::kDegPerRad);
    }
  }
  EXPECT_LT(worst, 0.5);
  // The output exists now: not replaced without force.
  EXPECT_THAT(error_of([&] { import_motion(o); }), HasSubstr(o.output));
}

TEST(Retarget, AnAngleTableOfAHandModelInDegrees) {
  TempDir dir;
  // Flexion of the index finger only; the other DoFs stay at rest (0).
  core::write_text_file_atomic(dir.file("table.csv"), "time, index1.y, index2.y, index3.y\n0.0, 10, 20, 15\n"
                                                "0.02, 20, 40, 30\n0.04, 30, 60, 45\n");
  MotionImportOptions o;
  o.input = dir.file("table.csv");
  o.hand_model_path = fingertrack::testing::config_path("hand/pavllo2018.toml");
  o.source_hand_model_path = fingertrack::testing::config_path("hand/qualisys-glove13.toml");
  o.degrees = true;
  o.output = dir.file("m.h5");
  const MotionImportSummary s = import_motion(o);
  EXPECT_EQ(s.kind, "angle table");
  const io::MotionClip c = io::read_motion_file(o.output);
  ASSERT_EQ(c.num_frames, 3);
  EXPECT_NEAR(c.fps, 50.0, 1e-6);
  const hand::HandModel m = pavllo();
  const int J = m.num_dofs();
  EXPECT_NEAR(c.angles[size_t(2 * J + m.dof_index("index2.y"))] * core::kDegPerRad, 60.0, 0.05);
  EXPECT_NEAR(c.angles[size_t(1 * J + m.dof_index("index1.y"))] * core::kDegPerRad, 20.0, 0.05);
  EXPECT_NEAR(c.angles[size_t(1 * J + m.dof_index("middle2.y"))] * core::kDegPerRad, 0.0, 0.05);
  // A column that is no DoF of the source model, a bad number: named with file and line.
  core::write_text_file_atomic(dir.file("bad.csv"), "time, index9.y\n0, 1\n");
  o.input = dir.file("bad.csv");
  o.output = dir.file("m2.h5");
  EXPECT_THAT(error_of([&] { import_motion(o); }), HasSubstr("bad.csv:1: column 'index9.y'"));
  core::write_text_file_atomic(dir.file("bad2.csv"), "time, index1.y\n0, 1\n0.1, x\n");
  o.input = dir.file("bad2.csv");
  EXPECT_THAT(error_of([&] { import_motion(o); }), HasSubstr("bad2.csv:3: column 'index1.y' = 'x'"));
}

TEST(Retarget, BadCorrespondencesAreOneLineErrorsNamingFileAndItem) {
  const hand::HandModel m = pavllo();
  const std::vector<double> q = known_angles(m, 10);
  const SourceMotion motion = source_motion_from_glove(bvh_of(m, q, 10));
  BoneCorrespondence c = bvh_bones(m);
  c.bones["indx1"] = "J_index1";
  std::string msg = error_of([&] { retarget(motion, c, m, {}, nullptr); });
  EXPECT_THAT(msg, HasSubstr("bones.toml"));
  EXPECT_THAT(msg, HasSubstr("'indx1' is not a bone of hand model 'pavllo2018'"));
  EXPECT_EQ(msg.find('\n'), std::string::npos);
  c = bvh_bones(m);
  c.bones["index2"] = "LeftHandIndex2";
  msg = error_of([&] { retarget(motion, c, m, {}, nullptr); });
  EXPECT_THAT(msg, HasSubstr("bones.toml: bones.index2: source joint 'LeftHandIndex2' is not in built.bvh"));
  c = bvh_bones(m);
  c.bones.erase("hand");
  EXPECT_THAT(error_of([&] { retarget(motion, c, m, {}, nullptr); }), HasSubstr("root (wrist) must be mapped"));
  c = bvh_bones(m);
  c.bones.erase("pinky1");
  c.bones.erase("ring1");
  c.bones.erase("middle1");
  EXPECT_THAT(error_of([&] { retarget(motion, c, m, {}, nullptr); }), HasSubstr("at least two fingers"));
  c = bvh_bones(m);
  c.bones["index2"] = c.bones.at("index1");
  EXPECT_THAT(error_of([&] { retarget(motion, c, m, {}, nullptr); }),
              HasSubstr("bones.index2: source joint '" + c.bones.at("index1") + "' is already mapped to bone 'index1'"));
  // A frame whose mapped wrist and knuckles coincide has no hand frame.
  SourceMotion flat = motion;
  const size_t N = size_t(flat.num_joints());
  std::fill(flat.p.begin() + long(3 * N * 3), flat.p.begin() + long(4 * N * 3), 0.0);
  EXPECT_THAT(error_of([&] { retarget(flat, bvh_bones(m), m, {}, nullptr); }),
              HasSubstr("frame 3: the mapped wrist and knuckles coincide or are collinear"));
  // The file format.
  EXPECT_THAT(error_of([] { parse_bone_correspondence("[bones]\nindex1 = 3\n", "b.toml"); }), HasSubstr("b.toml"));
  EXPECT_THAT(error_of([] { parse_bone_correspondence("hand = \"both\"\n[bones]\nhand = \"H\"\n", "b.toml"); }),
              HasSubstr("'hand'"));
  EXPECT_THAT(error_of([] { parse_bone_correspondence("colour = 1\n[bones]\nhand = \"H\"\n", "b.toml"); }),
              HasSubstr("colour"));
  const BoneCorrespondence ok = parse_bone_correspondence(
      "hand = \"left\"\n[bones]\nhand = \"LeftHand\"\nindex_tip = \"LeftHandIndex3/end\"\n", "b.toml");
  EXPECT_EQ(ok.hand, "left");
  EXPECT_EQ(ok.bones.at("index_tip"), "LeftHandIndex3/end");
}

// The chain solve is sized at compile time (chain_solver.h): a longer finger is refused.
TEST(Retarget, AFingerChainLongerThanTheSolverTakesIsRefusedNamingTheModel) {
  const hand::HandModel m = pavllo();
  std::string text = m.config_text();
  for (const char* bone : {"name = \"index2\"", "name = \"index3\""}) {
    const size_t at = text.find("dofs = [\"y\"]", text.find(bone));
    ASSERT_NE(at, std::string::npos) << bone;
    const size_t end = text.find('\n', text.find("limits_deg", at));
    text.replace(at, end - at, "dofs = [\"x\", \"y\", \"z\"]\nlimits_deg = [[-5, 5], [0, 90], [-5, 5]]");
  }
  const hand::HandModel longer = hand::HandModel::parse(text, "long.toml");
  const SourceMotion motion = source_motion_from_glove(bvh_of(m, known_angles(m, 5), 5));
  const std::string msg = error_of([&] { retarget(motion, bvh_bones(m), longer, {}, nullptr); });
  EXPECT_THAT(msg, HasSubstr("hand model 'pavllo2018'"));
  EXPECT_THAT(msg, HasSubstr("chain from bone 'index1' has 9 DoFs"));
  EXPECT_THAT(msg, HasSubstr("at most 8"));
}

TEST(Retarget, TheShippedAxisNeuronCorrespondenceNamesEveryBoneOfTheModel) {
  const hand::HandModel m = pavllo();
  const BoneCorrespondence c = load_bone_correspondence(fingertrack::testing::config_path("map/bones_axis_neuron.toml"));
  EXPECT_EQ(int(c.bones.size()), m.num_bones());
  for (const auto& [bone, joint] : c.bones) EXPECT_GE(m.bone_index(bone), 0) << bone;
}

TEST(Retarget, AStraightHandCannotTellItsSideUnlessTold) {
  const hand::HandModel m = pavllo();
  const std::vector<double> q(size_t(10 * m.num_dofs()), 0.0);
  const SourceMotion motion = source_motion_from_glove(bvh_of(m, q, 10));
  EXPECT_THAT(error_of([&] { retarget(motion, bvh_bones(m), m, {}, nullptr); }),
              HasSubstr("set hand = \"left\" or \"right\""));
  BoneCorrespondence c = bvh_bones(m);
  c.hand = "right";
  const io::MotionClip clip = retarget(motion, c, m, {}, nullptr);
  for (float v : clip.angles) EXPECT_NEAR(v, 0.0, 1e-3);
}

TEST(MotionSources, AMotionFileOfAnotherDofSetIsRefusedNamingFileAndDof) {
  TempDir dir;
  io::MotionClip c;
  c.fps = 60;
  c.hand = "left";
  c.joint_names = {"index1.x", "index1.y"};
  c.num_frames = 2;
  c.angles = {0, 0, 0, 0};
  io::write_motion_file(dir.file("other.h5"), c);
  const std::string msg = error_of([&] { load_motion_clip(dir.file("other.h5"), pavllo()); });
  EXPECT_THAT(msg, HasSubstr(dir.file("other.h5")));
  EXPECT_THAT(msg, HasSubstr("no DoF 'index1.z'"));
}

TEST(MotionSources, SessionsDrawTheirSourceByWeightAndPlayTheClip) {
  TempDir dir;
  const hand::HandModel m = pavllo();
  // A clip holding one pose (with a gap in /time): sessions that play it hold that pose.
  io::MotionClip c;
  c.fps = 30;
  c.hand = m.hand_side();
  c.joint_names = m.joint_names();
  c.num_frames = 20;
  const std::vector<double> q = known_angles(m, 1);
  for (int t = 0; t < 20; ++t)
    for (double v : q) c.angles.push_back(float(v));
  for (int t = 0; t < 20; ++t) c.time.push_back(t < 10 ? t / 30.0 : (t + 7) / 30.0);
  io::write_motion_file(dir.file("pose.h5"), c);

  SimOptions o = testing::default_options();
  MotionSourceOptions gen, file;
  file.kind = "file";
  file.path = dir.file("pose.h5");
  file.weight = 3.0;
  file.time_warp = {0.8, 1.2};
  o.motion.sources = {gen, file};
  const Simulator sim(o);
  int files = 0, generators = 0;
  for (int i = 0; i < 40; ++i) {
    const SessionPlan plan{"S1", "S1_01", "train", i, 240};
    (sim.session_uses_generator(plan) ? generators : files)++;
    if (i >= 4) continue;
    const io::Session s = simulate_session(sim, plan, "t").session;
    const bool gen_session = sim.session_uses_generator(plan);
    EXPECT_EQ(s.has_calibration_pose(), gen_session);
    if (gen_session) continue;
    for (int64_t t = 0; t < s.num_frames; ++t)
      for (int j = 0; j < m.num_dofs(); ++j)
        ASSERT_NEAR(s.truth_angles[size_t(t * m.num_dofs() + j)], q[size_t(j)], 1e-5);
  }
  EXPECT_GT(files, 20);  // ~30 of 40 expected
  EXPECT_GT(generators, 3);
  // A source kept to the test split: train sessions use the generator.
  SimOptions ot = o;
  ot.motion.sources = {file};
  ot.motion.sources[0].splits = {"test"};
  const Simulator test_only(ot);
  EXPECT_EQ(test_only.session_source({"S1", "S1_01", "train", 0, 60}), -1);
  EXPECT_TRUE(test_only.session_uses_generator({"S1", "S1_01", "train", 0, 60}));
  EXPECT_EQ(test_only.session_source({"S4", "S4_01", "test", 1, 60}), 0);
  // Without sources: the generator, as before.
  EXPECT_EQ(Simulator(testing::default_options()).session_source({"S1", "S1_01", "train", 0, 60}), -1);
}

TEST(MotionSources, ConfigEntriesAreCheckedNamingTheField) {
  const std::string base = core::read_text_file(testing::default_config());
  auto error_with = [&](const std::string& extra) {
    return error_of([&] { parse_sim_options(base + extra, "scenario.toml", "/tmp"); });
  };
  EXPECT_THAT(error_with("\n[[motion.sources]]\nkind = \"bvh\"\n"), HasSubstr("motion.sources[0].kind"));
  EXPECT_THAT(error_with("\n[[motion.sources]]\nkind = \"file\"\n"), HasSubstr("motion.sources[0].path"));
  EXPECT_THAT(error_with("\n[[motion.sources]]\nweight = 0\n"), HasSubstr("motion.sources[0].weight"));
  EXPECT_THAT(error_with("\n[[motion.sources]]\nspeed = 2\n"), HasSubstr("speed"));
  EXPECT_THAT(error_with("\n[[motion.sources]]\nsplits = [\"tset\"]\n"), HasSubstr("motion.sources[0].splits = tset"));
  const SimOptions o = parse_sim_options(
      base + "\n[[motion.sources]]\nweight = 2\n[[motion.sources]]\nkind = \"file\"\npath = \"m.h5\"\n"
             "time_warp = [0.9, 1.1]\nnoise_deg = 1.5\n",
      "scenario.toml", "/data");
  ASSERT_EQ(o.motion.sources.size(), 2u);
  EXPECT_EQ(o.motion.sources[0].kind, "generator");
  EXPECT_EQ(o.motion.sources[1].path, "/data/m.h5");
  EXPECT_EQ(o.motion.sources[1].noise_deg, 1.5);
}

}  // namespace
}  // namespace fingertrack::sim
