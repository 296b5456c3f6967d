#pragma once
// Running a helper program (the plot scripts): no shell, arguments passed as they are.
#include <string>
#include <vector>

namespace fingertrack {

// Runs argv[0] (a path) with its arguments and waits. Returns its exit code, or -1 when it
// could not be started or did not exit normally. `output` (may be null) receives what it
// wrote to stdout and stderr.
int run_program(const std::vector<std::string>& argv, std::string* output = nullptr);

}  // namespace fingertrack
