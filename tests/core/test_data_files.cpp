// data_dir / data_file: relative to the executable, or $FINGERTRACK_DATA_DIR.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "fingertrack/core/data_files.h"

namespace fingertrack::core {
namespace {

namespace fs = std::filesystem;

TEST(DataFiles, BesideTheExecutableUnlessTheEnvironmentSaysOtherwise) {
  const std::string exe = executable_path();
  ASSERT_FALSE(exe.empty());
  EXPECT_TRUE(fs::exists(exe));
  const char* old = std::getenv("FINGERTRACK_DATA_DIR");
  const std::string saved = old ? old : "";
  unsetenv("FINGERTRACK_DATA_DIR");
  const fs::path expect = (fs::path(exe).parent_path().parent_path() / "share/fingertrack").lexically_normal();
  EXPECT_EQ(data_dir(), expect.string());
  EXPECT_EQ(data_file("configs/x.toml"), expect.string() + "/configs/x.toml");
  setenv("FINGERTRACK_DATA_DIR", "/opt/ft", 1);
  EXPECT_EQ(data_file("configs/x.toml"), "/opt/ft/configs/x.toml");
  setenv("FINGERTRACK_DATA_DIR", "", 1);
  EXPECT_EQ(data_dir(), expect.string());
  if (old) setenv("FINGERTRACK_DATA_DIR", saved.c_str(), 1); else unsetenv("FINGERTRACK_DATA_DIR");
}

TEST(DataFiles, TheBuildTreeHasTheDefaultConfigs) {
  // CMake links build/share/fingertrack to the source folders (test executables sit one
  // folder below the build root, like bin/fingertrack).
  EXPECT_TRUE(fs::exists(data_file("configs/sim/default.toml"))) << data_dir();
  EXPECT_TRUE(fs::exists(data_file("configs/hand/pavllo2018.toml")));
  EXPECT_TRUE(fs::exists(data_file("scripts/plot_report.py")));
}

}  // namespace
}  // namespace fingertrack::core
