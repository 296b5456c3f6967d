#include "fingertrack/dataset/recipe.h"

#include <gmock/gmock.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack::dataset {
namespace {

using ::testing::HasSubstr;

struct RecipeDir {
  testing::TempDir dir;
  RecipeDir() {
    core::write_text_file_atomic(dir.file("a.csv"), "time,m X,m Y,m Z\n0,0,0,0\n");
    core::write_text_file_atomic(dir.file("hand.toml"), "# not read by the recipe parser\n");
  }
  Recipe parse(const std::string& body, const std::string& root = "") const {
    return parse_recipe(root + "[defaults]\nhand = \"hand.toml\"\n[[subjects]]\nname = \"A\"\n[[subjects]]\nname = \"B\"\n" + body,
                        dir.file("dataset.toml"));
  }
  std::string error(const std::string& body) const {
    return fingertrack::testing::error_of([&] { parse(body); });
  }
};

const char* kTake = "[[takes]]\nmarkers = \"a.csv\"\nsubject = \"A\"\nsplit = \"train\"\n";

TEST(Recipe, TakesInheritDefaultsAndResolvePaths) {
  RecipeDir d;
  const Recipe r = d.parse(std::string(kTake) + "start_s = 1.0\nend_s = 2.0\ncalibration_pose = [1.0, 1.5]\n");
  ASSERT_EQ(r.takes.size(), 1u);
  const TakeSpec& t = r.takes[0];
  EXPECT_EQ(t.name, "a");  // the marker file's stem
  EXPECT_EQ(t.markers, d.dir.file("a.csv"));
  EXPECT_EQ(t.hand, d.dir.file("hand.toml"));
  EXPECT_EQ(t.start_s, 1.0);
  EXPECT_EQ(t.pose_end_s, 1.5);
  EXPECT_EQ(r.calibration, CalibrationScope::kSubject);
  EXPECT_FALSE(r.fusion_key.empty());
}

TEST(Recipe, BadRecipesNameLineAndKey) {
  RecipeDir d;
  const std::string f = d.dir.file("dataset.toml");
  EXPECT_THAT(d.error("[[takes]]\nmarkers = \"b.csv\"\nsubject = \"A\"\nsplit = \"train\"\n"),
              HasSubstr(f + ":8: 'takes[0].markers' names 'b.csv', which is not a file"));
  EXPECT_THAT(d.error("[[takes]]\nmarkers = \"a.csv\"\nsubject = \"C\"\nsplit = \"train\"\n"),
              HasSubstr("'takes[0].subject' 'C' is not declared in [[subjects]]"));
  EXPECT_THAT(d.error("[[takes]]\nmarkers = \"a.csv\"\nsubject = \"A\"\nsplit = \"dev\"\n"),
              HasSubstr("'takes[0].split' must be train, val or test, not 'dev'"));
  EXPECT_THAT(d.error(std::string(kTake) + "end_s = 5.0\n" + "[[takes]]\nname = \"b\"\nmarkers = \"a.csv\"\nsubject = \"A\"\nsplit = \"val\"\nstart_s = 4.0\n"),
              HasSubstr("'takes[1].start_s' / end_s: take 'b' overlaps take 'a'"));
  EXPECT_THAT(d.error(std::string(kTake) + "end_s = 5.0\n" + "[[takes]]\nname = \"b\"\nmarkers = \"a.csv\"\nsubject = \"A\"\nsplit = \"test\"\nstart_s = 5.0\n"),
              HasSubstr("'takes[1].split' = test leaks: subject 'A' is also in train"));
  EXPECT_THAT(d.error(std::string(kTake) + std::string(kTake)), HasSubstr("'takes[1].name' 'a' is used by another take"));
  EXPECT_THAT(d.error(std::string(kTake) + "color = 1\n"), HasSubstr("takes[0].color"));
  EXPECT_THAT(d.error("[fusion]\ncalib_frames = 0\n" + std::string(kTake)), HasSubstr("[fusion]: "));
  EXPECT_THAT(d.error(""), HasSubstr("the recipe has no [[takes]]"));
  EXPECT_THAT(d.error("[[subjects]]\nname = \"A\"\n" + std::string(kTake)), HasSubstr("'A' is declared twice"));
  EXPECT_THAT(d.error(std::string(kTake) + "start_s = 2.0\nend_s = 1.0\n"), HasSubstr("'takes[0].end_s' must be after start_s"));
  EXPECT_THAT(d.error("[simulate]\nscenario = \"a.csv\"\n" + std::string(kTake)),
              HasSubstr("'takes' and 'simulate' exclude each other"));
  // Disjoint ranges of one file, one subject in train and test, allowed explicitly.
  const Recipe ok = d.parse(std::string(kTake) + "end_s = 5.0\n" +
                                "[[takes]]\nname = \"b\"\nmarkers = \"a.csv\"\nsubject = \"A\"\nsplit = \"test\"\nstart_s = 5.0\n",
                            "allow_subject_overlap = true\n");
  EXPECT_EQ(ok.takes.size(), 2u);
}

TEST(Recipe, ShippedRecipesParse) {
  const Recipe q = read_recipe(testing::source_dir() + "/datasets/qualisys-glove13");
  ASSERT_EQ(q.takes.size(), 3u);
  EXPECT_EQ(q.takes[2].split, "test");
  EXPECT_EQ(q.takes[2].start_s, 42.0);
  // The subject's fitted hand, not the template: the tracker's reach test uses its geometry.
  for (const auto& t : q.takes) EXPECT_THAT(t.hand, HasSubstr("qualisys-glove13-dfki1.toml")) << t.name;
  const Recipe s = read_recipe(testing::source_dir() + "/datasets/sim-default/dataset.toml");
  EXPECT_TRUE(s.simulated);
  EXPECT_TRUE(s.takes.empty());
}

}  // namespace
}  // namespace fingertrack::dataset
