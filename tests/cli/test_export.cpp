// `fingertrack export`: reference conversion, refusals, and what it prints.
#include <gmock/gmock.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;
using testing::TempDir;

TEST(Export, FromReference) {
  TempDir dir;
  const std::string ref = testing::shared_data("pavllo2018");
  const std::string hand = testing::config_path("hand/pavllo2018.toml");
  const auto r = run_cli("export --from-reference " + ref + " --hand-model " + hand + " --out " +
                         dir.file("ref.pt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("marker network  27-200-150-200-27 (mlp, contract stateless)"));
  EXPECT_THAT(r.output, HasSubstr("joint network   27-200-200-200-26, 26 angles (rad)"));
  EXPECT_THAT(r.output, HasSubstr("hand model      stored"));
  EXPECT_TRUE(core::path_exists(dir.file("ref.pt")));
  // inspect reads the file back and prints the same description.
  const auto inspected = run_cli("inspect " + dir.file("ref.pt"));
  ASSERT_EQ(inspected.exit_code, 0) << inspected.output;
  EXPECT_THAT(inspected.output, HasSubstr("fingertrack model file"));
  EXPECT_THAT(inspected.output, HasSubstr("format version  2"));
  EXPECT_THAT(inspected.output, HasSubstr("markers         9: LEHAR, LEHAL, WHARHAR,"));
  EXPECT_THAT(inspected.output, HasSubstr("marker network  27-200-150-200-27 (mlp, contract stateless)"));
  EXPECT_THAT(inspected.output, HasSubstr("created by      fingertrack"));
  EXPECT_THAT(inspected.output, HasSubstr("reads it without libtorch; its TorchScript agrees with the weights"));
  // No overwrite without --force.
  const auto again = run_cli("export --from-reference " + ref + " --hand-model " + hand +
                             " --out " + dir.file("ref.pt"));
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_THAT(again.output, HasSubstr("exists already"));
  EXPECT_EQ(run_cli("export --from-reference " + ref + " --hand-model " + hand + " --out " +
                    dir.file("ref.pt") + " --force")
                .exit_code,
            0);
  const auto bare = run_cli("export --from-reference " + ref + " --no-hand-model --out " +
                            dir.file("bare.pt"));
  ASSERT_EQ(bare.exit_code, 0) << bare.output;
  EXPECT_THAT(bare.output, HasSubstr("hand model      none"));
  // The model is staged and checked under a temporary name: nothing else is left behind.
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"bare.pt", "ref.pt"}));
  // A file that is not a model: one line naming it.
  core::write_text_file_atomic(dir.file("junk.pt"), "not a model");
  const auto junk = run_cli("inspect " + dir.file("junk.pt"));
  EXPECT_EQ(junk.exit_code, 1);
  EXPECT_THAT(junk.output, HasSubstr(dir.file("junk.pt")));
}

// A model file from before weights.bin (the same archive without that entry and its index,
// rewritten by Python's zipfile): the runtime refuses it in one line saying what to do,
// inspect reads it through torch and says so, --upgrade writes a file the runtime reads.
TEST(Export, InspectUpgradesAFileWithoutPlainWeights) {
  TempDir dir;
  auto r = run_cli("-q export --from-reference " + testing::shared_data("pavllo2018") + " --out " + dir.file("new.pt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string script = dir.file("strip.py");
  core::write_text_file_atomic(script, R"(import json, sys, zipfile
src, dst = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w") as zo:
    for info in zi.infolist():
        if info.filename.endswith("/extra/weights.bin"):
            continue
        data = zi.read(info.filename)
        if info.filename.endswith("/extra/metadata.json"):
            meta = json.loads(data)
            del meta["weights"]
            data = json.dumps(meta, indent=2).encode()
        zo.writestr(info, data)
)");
  ASSERT_EQ(std::system((std::string(FT_PYTHON) + " " + script + " " + dir.file("new.pt") + " " +
                         dir.file("old.pt")).c_str()),
            0);
  r = run_cli("track --model " + dir.file("old.pt") + " --in " + dir.file("none.csv") + " --h5 " + dir.file("p.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("written by an older fingertrack"));
  EXPECT_THAT(r.output, HasSubstr("--upgrade NEW.pt"));
  r = run_cli("inspect " + dir.file("old.pt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("marker network  27-200-150-200-27"));
  EXPECT_THAT(r.output, HasSubstr("runtime         cannot read it: written by an older fingertrack"));
  r = run_cli("inspect " + dir.file("old.pt") + " --upgrade " + dir.file("up.pt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + dir.file("up.pt")));
  r = run_cli("inspect " + dir.file("up.pt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("reads it without libtorch"));
  r = run_cli("inspect " + dir.file("old.pt") + " --upgrade " + dir.file("up.pt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("exists already"));
}

TEST(Export, BadInvocationsAreOneLineErrors) {
  TempDir dir;
  auto r = run_cli("export --out " + dir.file("m.pt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("give exactly one of --run RUN or --from-reference DIR"));
  r = run_cli("export --from-reference " + dir.path() + " --no-hand-model --out " + dir.file("m.pt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("hand.csv"));
  r = run_cli("export --run " + dir.path() + " --out " + dir.file("m.pt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("fingertrack: error: "));
  EXPECT_FALSE(core::path_exists(dir.file("m.pt")));
}

}  // namespace
}  // namespace fingertrack
