// `fingertrack motion stats`: a report of two simulated sources, one-line errors for bad input.
#include <gmock/gmock.h>

#include <filesystem>

#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::run_cli;
using testing::TempDir;

TEST(MotionStatsCommand, ComparesTwoSimulatedDatasets) {
  TempDir dir;
  const std::string config = " --config " + testing::config_path("sim/default.toml");
  ASSERT_EQ(run_cli("-q simulate" + config + " --out " + dir.file("a") + " --minutes 0.2").exit_code, 0);
  ASSERT_EQ(run_cli("-q simulate" + config + " --out " + dir.file("b") + " --minutes 0.2 --seed 9").exit_code, 0);
  const auto r = run_cli("motion stats " + dir.file("a") + " " + dir.file("b") + " --split train --out " +
                         dir.file("out") + " --no-figures");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("correlation matrix distance"));
  EXPECT_THAT(r.output, HasSubstr("index2.y~index3.y"));
  EXPECT_TRUE(core::path_exists(dir.file("out/stats.json")));
  // One source: its own table.
  const auto one = run_cli("motion stats " + dir.file("a"));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_THAT(one.output, HasSubstr("PCs for 90 %"));
}

TEST(MotionStatsCommand, BadInputIsAOneLineError) {
  TempDir dir;
  for (const std::string& args :
       {"motion stats " + dir.file("none.h5"), "motion stats " + dir.path() + " --angles pred",
        "motion stats " + dir.path()}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_THAT(r.output, StartsWith("fingertrack: error: ")) << args;
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
  }
  EXPECT_NE(run_cli("motion stats").exit_code, 0);  // a source is required
}

}  // namespace
}  // namespace fingertrack
