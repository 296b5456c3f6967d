// The command line itself: --help lists exactly the commands that exist, unknown commands
// and options fail.
#include <gmock/gmock.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;

// apps/fingertrack/cmd_<name>.cpp: one command each; cmd_<group>_<sub>.cpp is a
// subcommand of the group (cmd_motion_stats.cpp: `motion stats`).
std::set<std::string> command_sources() {
  std::set<std::string> out;
  const std::string dir = testing::source_dir() + "/apps/fingertrack";
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("cmd_", 0) == 0 && e.path().extension() == ".cpp")
      out.insert(f.substr(4, std::min(f.find('_', 4), f.size() - 4) - 4));
  }
  return out;
}

TEST(Main, HelpListsExactlyTheExistingCommands) {
  const auto r = run_cli("--help");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const size_t at = r.output.find("Subcommands:");
  ASSERT_NE(at, std::string::npos) << r.output;
  std::istringstream lines(r.output.substr(at));
  std::string line;
  std::getline(lines, line);  // the heading
  std::set<std::string> listed;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (line.rfind("  ", 0) == 0 && (words >> name)) listed.insert(name);
  }
  EXPECT_EQ(listed, command_sources()) << r.output;
  // Every listed command has its own help.
  for (const std::string& c : listed) {
    const auto h = run_cli(c + " --help");
    EXPECT_EQ(h.exit_code, 0) << c << "\n" << h.output;
  }
}

TEST(Main, UnknownCommandsAndOptionsFail) {
  auto r = run_cli("frobnicate");
  EXPECT_NE(r.exit_code, 0);
  r = run_cli("");
  EXPECT_NE(r.exit_code, 0);  // a command is required
  r = run_cli("inspect --no-such-option x.h5");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("no-such-option"));
}

}  // namespace
}  // namespace fingertrack
