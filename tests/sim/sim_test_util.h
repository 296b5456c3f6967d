#pragma once
// Shared helpers of the sim tests: the default scenario, shortened.
#include <string>

#include "fingertrack/sim/options.h"
#include "test_support.h"

namespace fingertrack::sim::testing {

inline std::string default_config() { return fingertrack::testing::config_path("sim/default.toml"); }

inline SimOptions default_options() { return load_sim_options(default_config()); }

}  // namespace fingertrack::sim::testing
