#include "fingertrack/core/process.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_support.h"

namespace fingertrack::core {
namespace {

TEST(Process, ExitCodeAndOutputOfAProgram) {
  std::string out;
  EXPECT_EQ(run_program({"/bin/sh", "-c", "echo to-stdout; echo to-stderr >&2; exit 3"}, &out), 3);
  EXPECT_NE(out.find("to-stdout"), std::string::npos) << out;
  EXPECT_NE(out.find("to-stderr"), std::string::npos) << out;
  // Arguments go through as they are (no shell splitting or expansion).
  EXPECT_EQ(run_program({"/bin/sh", "-c", "test \"$0\" = 'a b $HOME'", "a b $HOME"}), 0);
  EXPECT_EQ(run_program({"/no/such/program"}, &out), -1);
  EXPECT_EQ(run_program({}), -1);
}

// A plot script is run without a shell; its figures are listed only when it succeeds.
TEST(Process, PlotScriptRunsAndListsItsFigures) {
  testing::TempDir dir;
  const std::string script = dir.file("plot.sh"), figs = dir.file("out/figures");
  std::ofstream(script) << "mkdir -p \"$1/figures\" && : > \"$1/figures/b.png\" && : > \"$1/figures/a.png\" && "
                           ": > \"$1/figures/notes.txt\"\n";
  PlotRun r = run_plot_script("/bin/sh", script, {dir.file("out")}, figs);
  EXPECT_TRUE(r.ok) << r.problem;
  EXPECT_EQ(r.problem, "");
  EXPECT_EQ(r.figures, (std::vector<std::string>{"a.png", "b.png"}));
  // The argument is one argument, spaces and $ included.
  r = run_plot_script("/bin/sh", script, {dir.file("o $HOME")}, dir.file("o $HOME/figures"));
  EXPECT_EQ(r.figures.size(), 2u) << r.problem;

  std::ofstream(script) << "echo 'Traceback (most recent call last):'; echo '  File plot.py'; "
                           "echo 'ModuleNotFoundError: No module named matplotlib'; echo; exit 2\n";
  r = run_plot_script("/bin/sh", script, {dir.file("out")}, figs);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.figures.empty());  // stale figures of an earlier run are not reported
  EXPECT_NE(r.problem.find("exit 2"), std::string::npos) << r.problem;
  EXPECT_NE(r.problem.find("): ModuleNotFoundError: No module named matplotlib"), std::string::npos) << r.problem;
  EXPECT_EQ(r.problem.find("Traceback"), std::string::npos) << r.problem;

  r = run_plot_script("/bin/sh", dir.file("missing.py"), {});
  EXPECT_NE(r.problem.find("plot script " + dir.file("missing.py") + " not found"), std::string::npos) << r.problem;
  r = run_plot_script(dir.file("no-python"), script, {});
  EXPECT_NE(r.problem.find("python interpreter"), std::string::npos) << r.problem;
  EXPECT_FALSE(r.ok);
}

}  // namespace
}  // namespace fingertrack::core
