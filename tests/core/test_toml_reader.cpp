// Strict TOML reading: positions, type errors, unknown keys, ranges.
#include "fingertrack/core/toml_reader.h"

#include <gmock/gmock.h>

#include <functional>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;

using fingertrack::testing::error_of;

TEST(TomlReader, SyntaxErrorsNameFileAndLine) {
  EXPECT_THAT(error_of([] { parse_toml_text("a = 1\nb = \n", "cfg.toml"); }),
              HasSubstr("cfg.toml:2: TOML syntax error"));
  testing::TempDir dir;
  EXPECT_THAT(error_of([&] { parse_toml_file(dir.file("none.toml")); }),
              HasSubstr(dir.file("none.toml")));
  write_text_file_atomic(dir.file("ok.toml"), "x = 2\n");
  EXPECT_EQ(parse_toml_file(dir.file("ok.toml"))["x"].value<int64_t>(), 2);
}

TEST(TomlReader, ReadsValuesAndFallbacks) {
  const toml::table root = parse_toml_text(
      "d = 2\nf = 0.5\nb = true\ns = \"hi\"\nv = [1, 2.5, 3]\nr = [0.1, 0.2]\nl = [\"a\", \"b\"]\n"
      "[t]\nk = 1\n",
      "cfg.toml");
  TomlReader r(root, "cfg.toml", "");
  EXPECT_EQ(r.get_double("d", 0.0), 2.0);  // integers are numbers too
  EXPECT_EQ(r.get_double("f", 0.0), 0.5);
  EXPECT_EQ(r.get_double("absent", 7.0), 7.0);
  EXPECT_TRUE(r.get_bool("b", false));
  EXPECT_EQ(r.get_string("s", ""), "hi");
  EXPECT_EQ(r.get_vec3("v", Eigen::Vector3d::Zero()), Eigen::Vector3d(1, 2.5, 3));
  double lo = -1, hi = -1;
  r.get_range("r", &lo, &hi);
  EXPECT_EQ(lo, 0.1);
  EXPECT_EQ(hi, 0.2);
  r.get_range("absent_range", &lo, &hi);  // untouched
  EXPECT_EQ(lo, 0.1);
  EXPECT_EQ(r.get_strings("l", {}), (std::vector<std::string>{"a", "b"}));
  const toml::table* t = r.table("t");
  ASSERT_NE(t, nullptr);
  TomlReader tr(*t, "cfg.toml", "t");
  EXPECT_EQ(tr.get_int32("k", 0), 1);
  EXPECT_EQ(tr.where("k"), "cfg.toml:9");
  EXPECT_EQ(tr.path("k"), "t.k");
  EXPECT_NO_THROW(tr.finish());
  EXPECT_NO_THROW(r.finish());
}

TEST(TomlReader, UnknownKeysAndBadValuesNameKeyFileAndLine) {
  const toml::table root = parse_toml_text(
      "n = \"x\"\nbig = 4294967297\nr = [2, 1]\nv = [1, 2]\nnan = nan\n[opt]\nnoise_m = 1\n",
      "cfg.toml");
  TomlReader r(root, "cfg.toml", "");
  EXPECT_THAT(error_of([&] { r.get_double("n", 0); }), HasSubstr("cfg.toml:1: 'n' must be a number"));
  EXPECT_THAT(error_of([&] { r.get_int32("big", 0); }),
              HasSubstr("cfg.toml:2: 'big' = 4294967297 is out of range"));
  EXPECT_EQ(r.get_int("big", 0), 4294967297);  // fine as a 64-bit value
  double lo = 0, hi = 0;
  EXPECT_THAT(error_of([&] { r.get_range("r", &lo, &hi); }), HasSubstr("low <= high"));
  EXPECT_THAT(error_of([&] { r.get_vec3("v", Eigen::Vector3d::Zero()); }),
              HasSubstr("'v' must hold 3 numbers, not 2"));
  EXPECT_THAT(error_of([&] { r.get_double("nan", 0); }), HasSubstr("'nan' must be finite"));
  TomlReader o(*r.table("opt"), "cfg.toml", "opt");
  EXPECT_THAT(error_of([&] { o.finish(); }), HasSubstr("cfg.toml:7: unknown key 'opt.noise_m'"));
  EXPECT_NO_THROW(r.finish());  // every root key was asked for
  EXPECT_EQ(toml_where("f", nullptr), "f");
}

}  // namespace
}  // namespace fingertrack
