#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/gestures.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

hand::HandModel reference_model() {
  return hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
}

TEST(Glob, MatchesWholeNames) {
  EXPECT_TRUE(glob_match("*1.y", "index1.y"));
  EXPECT_TRUE(glob_match("index*", "index3.y"));
  EXPECT_FALSE(glob_match("index*", "middle1.y"));
  EXPECT_TRUE(glob_match("[imrp]*[12].y", "pinky2.y"));
  EXPECT_FALSE(glob_match("[imrp]*[12].y", "thumb1.y"));
  EXPECT_FALSE(glob_match("[imrp]*[12].y", "index3.y"));
  EXPECT_TRUE(glob_match("thumb?.x", "thumb2.x"));
  EXPECT_FALSE(glob_match("thumb?.x", "thumb.x"));
  EXPECT_TRUE(glob_match("[!t]*", "index1.x"));
  EXPECT_FALSE(glob_match("[!t]*", "thumb1.x"));
}

TEST(Gestures, DefaultLibraryResolvesInsideLimits) {
  const hand::HandModel m = reference_model();
  const SimOptions o = testing::default_options();
  const GestureLibrary lib = load_gestures(o.motion.gestures_path, m, o.motion);
  for (const char* name : {"rest", "open", "fist", "point", "thumbs_up", "ok_sign", "spread",
                           "cross_fingers", "pinch_index", "pinch_middle", "pinch_ring",
                           "pinch_pinky", "count1", "count2", "count3", "count4", "count5",
                           "grasp_cylinder", "grasp_sphere", "wiggle"})
    EXPECT_NE(lib.find(name), nullptr) << name;
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits();
  for (const Gesture& g : lib.gestures) {
    ASSERT_EQ(int(g.angles.size()), m.num_dofs());
    for (int d = 0; d < m.num_dofs(); ++d) {
      EXPECT_GE(g.angles[size_t(d)], lo[d] - 1e-12) << g.name << " " << m.dofs()[size_t(d)].name;
      EXPECT_LE(g.angles[size_t(d)], hi[d] + 1e-12) << g.name << " " << m.dofs()[size_t(d)].name;
    }
  }
  // The fist curls every finger far more than the open hand.
  const int pip = m.dof_index("middle2.y");
  EXPECT_GT(lib.find("fist")->angles[size_t(pip)], 80 * core::kRadPerDeg);
  EXPECT_NEAR(lib.find("open")->angles[size_t(pip)], 0.0, 1e-12);
  // Bases chain: count2 keeps count1's straight index and straightens the middle finger.
  EXPECT_NEAR(lib.find("count2")->angles[size_t(m.dof_index("index2.y"))], 0.0, 1e-12);
  EXPECT_NEAR(lib.find("count2")->angles[size_t(pip)], 0.0, 1e-12);
  EXPECT_GT(lib.find("count1")->angles[size_t(pip)], 80 * core::kRadPerDeg);
  EXPECT_FALSE(lib.find("wiggle")->oscillate_dofs.empty());
}

TEST(Gestures, TouchGesturesBringThePadsTogether) {
  const hand::HandModel m = reference_model();
  const SimOptions o = testing::default_options();
  const GestureLibrary lib = load_gestures(o.motion.gestures_path, m, o.motion);
  for (const char* name : {"pinch_index", "pinch_middle", "pinch_ring", "pinch_pinky", "ok_sign"}) {
    const Gesture* g = lib.find(name);
    ASSERT_NE(g, nullptr);
    EXPECT_GE(g->touch_distance_m, 0.0) << name;
    EXPECT_LT(g->touch_distance_m, 0.008) << name;  // within 8 mm, target 2 mm
  }
  // The pad is on the palmar side: the index pad lies opposite the nail marker.
  const int tip = m.bone_index("index_tip");
  const ContactPoint pad = finger_pad(m, o.motion, tip);
  const Eigen::Vector3d nail = m.markers()[size_t(m.marker_index("LMIF"))].p_BM;
  EXPECT_LT(pad.p_B.dot(nail), 0.0);
  EXPECT_NEAR(pad.p_B.norm(), m.bones()[size_t(tip)].radius, 1e-9);
}

TEST(Gestures, BadLibrariesNameTheProblem) {
  const hand::HandModel m = reference_model();
  const MotionOptions mo;
  auto msg = [&](const std::string& text) {
    try {
      parse_gestures(text, "g.toml", m, mo);
    } catch (const core::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = msg("[[gesture]]\nname = \"a\"\nangles = [[\"elbow*\", 10]]\n");
  EXPECT_NE(e.find("'elbow*' matches no DoF"), std::string::npos) << e;
  EXPECT_NE(e.find("g.toml:"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\nbase = \"b\"\n");
  EXPECT_NE(e.find("'b' is not a gesture defined before"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\nspeed = 3\n");
  EXPECT_NE(e.find("unknown key 'gesture[0].speed'"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\ntouch = [\"thumb_tip\", \"nose\"]\n");
  EXPECT_NE(e.find("'nose'"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\n[[gesture]]\nname = \"a\"\n");
  EXPECT_NE(e.find("defined twice"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\nangles = [[\"*.y\"]]\n");
  EXPECT_NE(e.find("pairs"), std::string::npos) << e;
  e = msg("x = 1\n");
  EXPECT_NE(e.find("unknown key 'x'"), std::string::npos) << e;
}

}  // namespace
}  // namespace fingertrack::sim

namespace fingertrack::sim {
namespace {

TEST(Gestures, RangesAndClosureDrawAFamilyOfPoses) {
  const hand::HandModel m = reference_model();
  const MotionOptions mo;
  const GestureLibrary lib = parse_gestures(
      "[[gesture]]\nname = \"grip\"\nangles = [[\"index2.y\", 40, 60], [\"middle1.y\", 30]]\n"
      "closure = { dofs = \"middle1.y\", range = [0.5, 1.5] }\n"
      "[[gesture]]\nname = \"fixed\"\nangles = [[\"index2.y\", 20]]\n",
      "g.toml", m, mo);
  const Gesture* g = lib.find("grip");
  ASSERT_NE(g, nullptr);
  const int pip = m.dof_index("index2.y"), mcp = m.dof_index("middle1.y");
  EXPECT_NEAR(g->angles[size_t(pip)], 50 * core::kRadPerDeg, 1e-12);  // the mid of the range
  EXPECT_NEAR(g->half_range[size_t(pip)], 10 * core::kRadPerDeg, 1e-12);
  Rng rng(3);
  std::vector<double> q;
  double lo = 1e9, hi = -1e9, clo = 1e9, chi = -1e9;
  for (int i = 0; i < 500; ++i) {
    g->draw(rng, &q);
    lo = std::min(lo, q[size_t(pip)]), hi = std::max(hi, q[size_t(pip)]);
    clo = std::min(clo, q[size_t(mcp)]), chi = std::max(chi, q[size_t(mcp)]);
  }
  EXPECT_GE(lo, 40 * core::kRadPerDeg - 1e-12);
  EXPECT_LE(hi, 60 * core::kRadPerDeg + 1e-12);
  EXPECT_GT(hi - lo, 15 * core::kRadPerDeg);          // the draws span the range
  EXPECT_GE(clo, 15 * core::kRadPerDeg - 1e-12);      // 30 deg x [0.5, 1.5]
  EXPECT_LE(chi, 45 * core::kRadPerDeg + 1e-12);
  EXPECT_GT(chi - clo, 20 * core::kRadPerDeg);
  // A gesture without ranges takes no draw: the stream is left as it was.
  Rng a(5), b(5);
  lib.find("fixed")->draw(a, &q);
  EXPECT_EQ(a.next_u64(), b.next_u64());
  EXPECT_NEAR(q[size_t(pip)], 20 * core::kRadPerDeg, 1e-12);
}

TEST(Gestures, DefaultLibraryHasTheGraspRepertoire) {
  const hand::HandModel m = reference_model();
  const SimOptions o = testing::default_options();
  const GestureLibrary lib = load_gestures(o.motion.gestures_path, m, o.motion);
  for (const char* name : {"power_cylinder", "power_small_diameter", "power_sphere",
                           "precision_sphere", "tip_pinch", "palmar_pinch", "lateral_pinch",
                           "tripod", "hook", "parallel_extension", "index_point", "disk"})
    EXPECT_NE(lib.find(name), nullptr) << name;
  for (const char* name : {"tip_pinch", "palmar_pinch", "tripod"})
    EXPECT_LT(lib.find(name)->touch_distance_m, 0.008) << name;
  // The hook flexes the PIP far more than the MCP; the flat-finger grasp the reverse.
  const int mcp = m.dof_index("ring1.y"), pip = m.dof_index("ring2.y");
  EXPECT_GT(lib.find("hook")->angles[size_t(pip)] - lib.find("hook")->angles[size_t(mcp)], 50 * core::kRadPerDeg);
  EXPECT_GT(lib.find("parallel_extension")->angles[size_t(mcp)] -
                lib.find("parallel_extension")->angles[size_t(pip)], 40 * core::kRadPerDeg);
}

TEST(Gestures, BadRangesNameTheProblem) {
  const hand::HandModel m = reference_model();
  const MotionOptions mo;
  auto msg = [&](const std::string& text) {
    try {
      parse_gestures(text, "g.toml", m, mo);
    } catch (const core::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = msg("[[gesture]]\nname = \"a\"\nangles = [[\"index2.y\", 60, 40]]\n");
  EXPECT_NE(e.find("low must not exceed high"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\nangles = [[\"index2.y\", 1, 2, 3]]\n");
  EXPECT_NE(e.find("triples"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\nclosure = { dofs = \"elbow\", range = [0.5, 1] }\n");
  EXPECT_NE(e.find("'elbow' matches no DoF"), std::string::npos) << e;
  e = msg("[[gesture]]\nname = \"a\"\nclosure = { dofs = \"*.y\", range = [0.5, 3] }\n");
  EXPECT_NE(e.find("gesture[0].closure.range"), std::string::npos) << e;
}

}  // namespace
}  // namespace fingertrack::sim
