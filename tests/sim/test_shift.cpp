// The prior-shift benchmark sets (configs/sim/shift/*.toml): test-only scenarios whose
// motion lies outside the training generator's ranges. These tests hold the sets to that
// claim, against the generator they were written against (default-2026-12.toml) and the
// current default, and check that each has its dataset recipe.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <set>

#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/dataset.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/sim/simulator.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kSets = {"mcp-pip-independent", "hook-claw", "dip-hyperextension",
                                        "static-holds",        "fast",      "hand-size"};

SimOptions shift_options(const std::string& name) {
  return load_sim_options(fingertrack::testing::config_path("sim/shift/" + name + ".toml"));
}
SimOptions old_default() { return load_sim_options(fingertrack::testing::config_path("sim/default-2026-12.toml")); }
SimOptions new_default() { return testing::default_options(); }

TEST(ShiftSets, EveryScenarioHasItsSetAndNoOther) {
  std::set<std::string> found;
  for (const auto& e : fs::directory_iterator(fingertrack::testing::config_path("sim/shift"))) {
    const std::string f = e.path().filename().string();
    if (e.path().extension() == ".toml" && f.find(".gestures.") == std::string::npos)
      found.insert(e.path().stem().string());
  }
  EXPECT_EQ(found, std::set<std::string>(kSets.begin(), kSets.end()));
}

TEST(ShiftSets, AreTestOnlyRecipesOfTheOldGenerator) {
  const std::string old_path = fs::canonical(fingertrack::testing::config_path("sim/default-2026-12.toml")).string();
  for (const std::string& name : kSets) {
    SCOPED_TRACE(name);
    const SimOptions o = shift_options(name);
    EXPECT_EQ(o.dataset.train_minutes, 0.0);
    EXPECT_EQ(o.dataset.val_minutes, 0.0);
    EXPECT_GT(o.dataset.test_minutes, 0.0);
    EXPECT_LE(o.dataset.test_minutes, 3.0);  // cheap to evaluate
    for (const SessionPlan& p : plan_dataset(o)) EXPECT_EQ(p.split, "test");
    ASSERT_EQ(o.bases.size(), 1u);
    EXPECT_EQ(fs::canonical(o.bases[0]).string(), old_path);
    EXPECT_NO_THROW(Simulator{o});  // hand model, gestures, motion limits all resolve
    // Its recipe: datasets/shift-<name>, simulating exactly this scenario, and saying it
    // is test only.
    const std::string dir = fingertrack::testing::source_dir() + "/datasets/shift-" + name;
    const std::string recipe = core::read_text_file(dir + "/dataset.toml");
    EXPECT_NE(recipe.find("scenario = \"../../configs/sim/shift/" + name + ".toml\""), std::string::npos);
    EXPECT_NE(core::read_text_file(dir + "/README.md").find("Test only"), std::string::npos);
  }
}

// Frames of `seconds` of one session's finger motion (angles, radians).
std::vector<std::vector<double>> motion_of(const SimOptions& o, const hand::HandModel& model, double seconds,
                                           uint64_t seed) {
  const GestureLibrary lib = load_gestures(o.motion.gestures_path, model, o.motion);
  MotionGenerator gen(model, o.motion, &lib, o.fps, seed);
  std::vector<std::vector<double>> out(size_t(seconds * o.fps), std::vector<double>(size_t(model.num_dofs())));
  for (auto& q : out) gen.next(q.data());
  return out;
}

// Share of frames (several sessions of the generator) where `pred` holds.
double share(const SimOptions& o, const std::function<bool(const std::vector<double>&)>& pred) {
  const hand::HandModel model = hand::HandModel::load(o.hand_model_path);
  int64_t hits = 0, n = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed)
    for (const auto& q : motion_of(o, model, 90.0, seed)) {
      hits += pred(q);
      ++n;
    }
  return double(hits) / double(n);
}

struct Finger {
  size_t mcp, pip, dip;
};
std::vector<Finger> fingers(const hand::HandModel& m) {
  std::vector<Finger> out;
  for (const char* f : {"index", "middle", "ring", "pinky"}) {
    const std::string s(f);
    out.push_back({size_t(m.dof_index(s + "1.y")), size_t(m.dof_index(s + "2.y")), size_t(m.dof_index(s + "3.y"))});
  }
  return out;
}

TEST(ShiftSets, HookAndClawPosturesLieOutsideTheTrainingMotion) {
  const hand::HandModel model = hand::HandModel::load(new_default().hand_model_path);
  const std::vector<Finger> F = fingers(model);
  const double deg = core::kRadPerDeg;
  // A finger clawed (MCP hyperextended, PIP flexed), hooked at the PIP limit with a
  // straight MCP, or in the intrinsic-plus table top (MCP flexed, fingers straight).
  auto extreme = [&](const std::vector<double>& q) {
    for (const Finger& f : F) {
      if (q[f.mcp] < -5 * deg && q[f.pip] > 60 * deg) return true;
      if (q[f.mcp] < 8 * deg && q[f.pip] > 100 * deg) return true;
      if (q[f.mcp] > 76 * deg && q[f.pip] < 10 * deg) return true;
    }
    return false;
  };
  const double shifted = share(shift_options("hook-claw"), extreme);
  EXPECT_GT(shifted, 0.35);
  EXPECT_LT(share(old_default(), extreme), 0.01);
  EXPECT_LT(share(new_default(), extreme), 0.03);
}

TEST(ShiftSets, DistalHyperextensionLiesOutsideTheTrainingMotion) {
  const hand::HandModel model = hand::HandModel::load(new_default().hand_model_path);
  const std::vector<Finger> F = fingers(model);
  const size_t ip = size_t(model.dof_index("thumb3.x"));
  auto hyper = [&](const std::vector<double>& q) {
    for (const Finger& f : F)
      if (q[f.dip] < -5 * core::kRadPerDeg) return true;
    return q[ip] < -16 * core::kRadPerDeg;  // beyond the model's thumb IP limit (-15)
  };
  EXPECT_GT(share(shift_options("dip-hyperextension"), hyper), 0.35);
  EXPECT_EQ(share(old_default(), hyper), 0.0);
  EXPECT_EQ(share(new_default(), hyper), 0.0);
}

// Correlation of MCP and PIP flexion over frames, pooled over the four fingers.
double mcp_pip_correlation(const SimOptions& o) {
  const hand::HandModel model = hand::HandModel::load(o.hand_model_path);
  const std::vector<Finger> F = fingers(model);
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, n = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed)
    for (const auto& q : motion_of(o, model, 90.0, seed))
      for (const Finger& f : F) {
        const double a = q[f.mcp], b = q[f.pip];
        sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b, n += 1;
      }
  const double cov = sxy / n - sx / n * sy / n;
  return cov / std::sqrt((sxx / n - sx * sx / n / n) * (syy / n - sy * sy / n / n));
}

TEST(ShiftSets, IndependentMcpAndPipDecorrelate) {
  const double shifted = mcp_pip_correlation(shift_options("mcp-pip-independent"));
  EXPECT_LT(std::abs(shifted), 0.15);
  EXPECT_GT(mcp_pip_correlation(old_default()), shifted + 0.3);
  EXPECT_GT(mcp_pip_correlation(new_default()), shifted + 0.2);
}

// The longest hold of a scenario's motion: after a random pose or any gesture.
double longest_hold(const SimOptions& o) {
  const hand::HandModel model = hand::HandModel::load(o.hand_model_path);
  double hold = o.motion.gesture_fraction < 1.0 ? o.motion.random_hold_s.hi : 0.0;
  if (o.motion.gesture_fraction > 0.0)
    for (const Gesture& g : load_gestures(o.motion.gestures_path, model, o.motion).gestures)
      hold = std::max(hold, g.hold_s.hi);
  return hold;
}

TEST(ShiftSets, TimingAndCouplingLieOutsideTheTrainingRanges) {
  for (const SimOptions& train : {old_default(), new_default()}) {
    SCOPED_TRACE(train.source);
    const SimOptions holds = shift_options("static-holds");
    EXPECT_EQ(holds.motion.gesture_fraction, 0.0);
    EXPECT_GT(holds.motion.random_hold_s.lo, longest_hold(train));
    EXPECT_LT(holds.motion.neighbour_coupling.hi, train.motion.neighbour_coupling.lo);
    const SimOptions fast = shift_options("fast");
    EXPECT_LT(fast.motion.transition_s.hi, train.motion.transition_s.lo + 1e-12);
    const SimOptions joints = shift_options("mcp-pip-independent");
    EXPECT_GT(joints.motion.joint_independence.lo, train.motion.joint_independence.hi);
  }
}

TEST(ShiftSets, HandSizesLieOutsideTheTrainingSubjects) {
  for (const SimOptions& train : {old_default(), new_default()}) {
    double lo = 10, hi = 0;
    for (const std::string& s : train.dataset.train_subjects) {
      lo = std::min(lo, train.subject(s)->length_scale);
      hi = std::max(hi, train.subject(s)->length_scale);
    }
    const SimOptions o = shift_options("hand-size");
    ASSERT_EQ(o.dataset.test_subjects.size(), 2u);
    bool smaller = false, larger = false;
    for (const std::string& s : o.dataset.test_subjects) {
      const double k = o.subject(s)->length_scale;
      EXPECT_TRUE(k < lo - 0.04 || k > hi + 0.04) << s << " " << k;
      smaller = smaller || k < lo;
      larger = larger || k > hi;
    }
    EXPECT_TRUE(smaller && larger);
  }
}

}  // namespace
}  // namespace fingertrack::sim
