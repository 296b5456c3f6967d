#pragma once
// Simulated sessions for the fusion tests (the default scenario, a chosen subject and
// length), with the hidden truth the simulator keeps.
#include <string>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/simulator.h"
#include "test_support.h"

namespace fingertrack::fusion::testing_util {

inline sim::SimulatedSession simulate(double seconds, const std::string& subject, int index) {
  const sim::SimOptions o = sim::load_sim_options(fingertrack::testing::config_path("sim/default.toml"));
  sim::Simulator simulator(o);
  sim::SessionPlan plan;
  plan.subject = subject;
  plan.session = subject + "_t" + std::to_string(index);
  plan.split = "test";
  plan.index = index;
  plan.num_frames = int64_t(seconds * o.fps);
  return sim::simulate_session(simulator, plan, "test");
}

inline hand::HandModel pavllo_model() {
  return hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
}

}  // namespace fingertrack::fusion::testing_util
