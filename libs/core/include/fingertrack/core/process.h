#pragma once
// Starting a helper program (the plotting scripts) and waiting for it.
#include <string>
#include <vector>

namespace fingertrack {

// Runs argv[0] (a path, not searched on PATH) with the arguments and waits. Returns its exit
// status, or -1 when it could not be started or did not exit normally.
int run_process(const std::vector<std::string>& argv);

}  // namespace fingertrack
