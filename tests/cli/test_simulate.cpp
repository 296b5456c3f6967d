// `fingertrack simulate`: same seed -> same file bytes, bad configs and refused output
// folders as one-line errors with a non-zero exit.
#include <gmock/gmock.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::run_cli;
using testing::TempDir;

std::string bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::set<std::string> files_in(const std::string& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

// The error line main prints, and nothing else (no usage text, no second line).
void expect_one_line_error(const testing::CommandResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, StartsWith("fingertrack: error: "));
  EXPECT_THAT(r.output, HasSubstr(needle));
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
}

const std::string kSmall = " --minutes 0.05";  // 3 s of training data, 8 short sessions

TEST(Simulate, SameSeedGivesTheSameFileBytesWhateverTheJobs) {
  TempDir dir;
  const std::string a = dir.file("a"), b = dir.file("b"), c = dir.file("c");
  const std::string config = " --config " + testing::config_path("sim/default.toml");
  ASSERT_EQ(run_cli("-q simulate" + config + " --out " + a + " --jobs 1" + kSmall).exit_code, 0);
  ASSERT_EQ(run_cli("-q simulate" + config + " --out " + b + " --jobs 2" + kSmall).exit_code, 0);
  ASSERT_EQ(run_cli("-q simulate" + config + " --out " + c + " --seed 7" + kSmall).exit_code, 0);
  const std::set<std::string> names = files_in(a);
  EXPECT_EQ(names.size(), 9u);  // 8 sessions + manifest, no temporary files left behind
  EXPECT_TRUE(names.count("manifest.toml"));
  EXPECT_EQ(files_in(b), names);
  for (const std::string& n : names) {
    EXPECT_EQ(bytes_of(a + "/" + n), bytes_of(b + "/" + n)) << n;
    if (n != "manifest.toml") {
      EXPECT_NE(bytes_of(a + "/" + n), bytes_of(c + "/" + n)) << n;
    }
  }
}

TEST(Simulate, BadConfigsAreOneLineErrorsNamingFileKeyAndRule) {
  TempDir dir;
  const std::string subjects =
      "[[subjects]]\nname = \"S1\"\n[[subjects]]\nname = \"S2\"\n[[subjects]]\nname = "
      "\"S3\"\n[[subjects]]\nname = \"S4\"\n";
  const std::string head = "hand_model = \"" + testing::config_path("hand/pavllo2018.toml") +
                           "\"\n[motion]\ngestures = \"\"\ngesture_fraction = 0.0\n";
  core::write_text_file_atomic(dir.file("key.toml"), head + "colour = 3\n" + subjects);
  expect_one_line_error(run_cli("simulate --config " + dir.file("key.toml") + " --out " +
                                dir.file("out")),
                        dir.file("key.toml") + ":5: unknown key 'motion.colour'");
  core::write_text_file_atomic(dir.file("rule.toml"), head + "[optics]\nnoise_mm = -1\n" + subjects);
  expect_one_line_error(run_cli("simulate --config " + dir.file("rule.toml") + " --out " +
                                dir.file("out")),
                        dir.file("rule.toml") + ": optics.noise_mm = -1: must be in [0, 50]");
  expect_one_line_error(run_cli("simulate --config " + dir.file("missing.toml") + " --out " +
                                dir.file("out")),
                        dir.file("missing.toml"));
  expect_one_line_error(run_cli("simulate --config " + testing::config_path("sim/default.toml") +
                                " --minutes 0 --out " + dir.file("out")),
                        "--minutes: must be > 0");
  EXPECT_FALSE(core::path_exists(dir.file("out")));  // nothing was created for a refused run
}

TEST(Simulate, OutputFolderHoldingFilesIsRefusedUnlessForced) {
  TempDir dir;
  const std::string out = dir.file("out");
  fs::create_directories(out);
  core::write_text_file_atomic(out + "/notes.txt", "mine");
  const std::string cmd =
      "-q simulate --config " + testing::config_path("sim/default.toml") + " --out " + out + kSmall;
  expect_one_line_error(run_cli(cmd), "output directory holds other files; use --force");
  EXPECT_EQ(files_in(out), (std::set<std::string>{"notes.txt"}));
  const auto forced = run_cli(cmd + " --force");
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_TRUE(core::path_exists(out + "/manifest.toml"));
  EXPECT_EQ(bytes_of(out + "/notes.txt"), "mine");
  // An empty existing folder is fine without --force.
  fs::create_directories(dir.file("empty"));
  EXPECT_EQ(run_cli("-q simulate --config " + testing::config_path("sim/default.toml") +
                    " --out " + dir.file("empty") + kSmall)
                .exit_code,
            0);
}

}  // namespace
}  // namespace fingertrack
