// Strict TOML reading: positions, type errors, unknown keys, ranges.
#include "fingertrack/core/toml_reader.h"

#include <gmock/gmock.h>

#include <functional>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack::core {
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

TEST(TomlReader, TypeErrorsNameTheValueGiven) {
  const toml::table root =
      parse_toml_text("n = \"x\"\nb = 3\nl = [1,\n  \"two\"]\nq = [1, 2.5]\n", "cfg.toml");
  TomlReader r(root, "cfg.toml", "");
  EXPECT_EQ(error_of([&] { r.get_double("n", 0); }), "cfg.toml:1: 'n' must be a number, got 'x'");
  EXPECT_EQ(error_of([&] { r.get_bool("b", false); }), "cfg.toml:2: 'b' must be true or false, got 3");
  // An element's own line, not the key's.
  EXPECT_THAT(error_of([&] { r.get_doubles("l", {}); }),
              HasSubstr("cfg.toml:4: 'l' must be an array of numbers, got [ 1, 'two' ]"));
  EXPECT_THAT(error_of([&] { r.get_ints("q", {}); }), HasSubstr("'q' must be an array of integers"));
  EXPECT_EQ(r.get_ints("absent", {7}), std::vector<int>{7});
  EXPECT_EQ(toml_text_of(*root.get("n")), "'x'");
}

TEST(TomlReader, ContextSchemaAndRequiredKeys) {
  const toml::table root =
      parse_toml_text("[[bone]]\nname = \"f1\"\noffset = [0, 1]\nradus = 1\n", "hand.toml");
  const toml::table& bone = *root["bone"].as_array()->get(0)->as_table();
  TomlReader r(bone, "hand.toml", "", "[[bone]] 'f1'");
  EXPECT_EQ(error_of([&] { r.expect_keys({"name", "offset", "radius"}); }),
            "hand.toml:4: [[bone]] 'f1': unknown key 'radus' (allowed: name, offset, radius)");
  EXPECT_EQ(error_of([&] { r.require("parent"); }),
            "hand.toml:1: [[bone]] 'f1': missing required key 'parent'");
  EXPECT_EQ(error_of([&] { r.get_vec3("offset", Eigen::Vector3d::Zero()); }),
            "hand.toml:3: [[bone]] 'f1': 'offset' must hold 3 numbers, not 2");
  EXPECT_EQ(error_of([&] { r.fail("name", ": no bone named 'f9'"); }),
            "hand.toml:2: [[bone]] 'f1': 'name': no bone named 'f9'");
  EXPECT_EQ(error_of([&] { r.fail_rule("keys 'a' and 'b' are exclusive", "offset"); }),
            "hand.toml:3: [[bone]] 'f1': keys 'a' and 'b' are exclusive");
  const toml::array& off = *r.array("offset");
  EXPECT_EQ(r.element_double(*off.get(1), "offset"), 1.0);
  TomlReader all(bone, "hand.toml", "");
  all.expect_keys({"name", "offset", "radus"});
  EXPECT_NO_THROW(all.finish());  // the schema's keys count as accounted for
  EXPECT_EQ(error_of([&] { TomlReader(bone, "hand.toml", "").finish("(see the docs)"); }),
            "hand.toml:2: unknown key 'name' (see the docs)");
}

}  // namespace
}  // namespace fingertrack::core

namespace fingertrack::core {
namespace {

// Every string, written as a TOML value and read back, is itself; ordinary strings keep the
// forms the written files have always had (basic "..." in configs, literal '...' in manifests).
TEST(TomlQuote, RoundTripsAndKeepsTheFilesForms) {
  EXPECT_EQ(toml_quote("gru"), "\"gru\"");
  EXPECT_EQ(toml_quote("S1_01.h5", true), "'S1_01.h5'");
  for (const std::string& s : {std::string("plain"), std::string("a \"quoted\" \\ back"),
                              std::string("line\nbreak\ttab"), std::string("it's"),
                              std::string("caf\xc3\xa9"), std::string("")}) {
    for (bool literal_ok : {false, true}) {
      const std::string text = "v = " + toml_quote(s, literal_ok) + "\n";
      const toml::table t = parse_toml_text(text, "q.toml");
      ASSERT_TRUE(t["v"].is_string()) << text;
      EXPECT_EQ(t["v"].value<std::string>().value(), s) << text;
      EXPECT_EQ(text.find('\n'), text.size() - 1) << "one line: " << text;
    }
  }
}

}  // namespace
}  // namespace fingertrack::core
