#pragma once
// Running a helper program (the plot scripts): no shell, arguments passed as they are.
#include <string>
#include <vector>

namespace fingertrack::core {

// Runs argv[0] (a path) with its arguments and waits. Returns its exit code, or -1 when it
// could not be started or did not exit normally. `output` (may be null) receives what it
// wrote to stdout and stderr.
int run_program(const std::vector<std::string>& argv, std::string* output = nullptr);

// One run of a plot script: `python script args...`.
struct PlotRun {
  bool ok = false;                   // it ran and exited 0
  std::string problem;               // why not, one line ("" when ok)
  std::vector<std::string> figures;  // when ok: the *.png names in figures_dir, sorted
};
// Figures are optional, so this never throws: a missing script or interpreter, a failed
// start or a non-zero exit (with the last line the script printed, which names e.g. a
// missing matplotlib) is in `problem`. figures_dir "" lists nothing.
PlotRun run_plot_script(const std::string& python, const std::string& script,
                        const std::vector<std::string>& args, const std::string& figures_dir = "");

}  // namespace fingertrack::core
