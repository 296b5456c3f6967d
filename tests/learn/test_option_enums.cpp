// The string-coded choices of the training config are enums with one list of names each:
// parse / to_string round-trip, the config and --set read the same names, unknown names are
// one-line errors listing the choices, and the shipped configs load unchanged.
#include <gtest/gtest.h>

#include <filesystem>

#include "fingertrack/learn/train_options.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;

TEST(OptionEnums, ParseAndToStringRoundTrip) {
  for (TargetSource t : {TargetSource::kFused, TargetSource::kTruth, TargetSource::kNone})
    EXPECT_EQ(parse_target_source(to_string(t), "x"), t);
  for (OcclusionMode m : {OcclusionMode::kCounts, OcclusionMode::kRecorded, OcclusionMode::kNone})
    EXPECT_EQ(parse_occlusion_mode(to_string(m), "x"), m);
  for (runtime::Activation a : {runtime::Activation::kRelu, runtime::Activation::kLinear})
    EXPECT_EQ(runtime::parse_activation(to_string(a), "x"), a);
  EXPECT_STREQ(to_string(TargetSource::kNone), "none");
  const std::string e = error_of([] { parse_target_source("fusd", "f.toml"); });
  EXPECT_NE(e.find("\"fusd\": expected \"fused\", \"truth\" or \"none\""), std::string::npos) << e;
  EXPECT_NE(error_of([] { parse_occlusion_mode("some", "f"); }).find("\"counts\", \"recorded\""),
            std::string::npos);
  EXPECT_NE(error_of([] { runtime::parse_activation("tanh", "f"); }).find("\"relu\" or \"linear\""),
            std::string::npos);
}

TEST(OptionEnums, ConfigAndSetReadTheSameNames) {
  const TrainOptions o = parse_train_options(
      "[data]\ntargets = \"none\"\n[marker]\nactivation = \"linear\"\n"
      "[marker.occlusion]\nmode = \"recorded\"\n", "f.toml");
  EXPECT_EQ(o.data.targets, TargetSource::kNone);
  EXPECT_EQ(o.marker.activation, runtime::Activation::kLinear);
  EXPECT_EQ(o.marker.occlusion.mode, OcclusionMode::kRecorded);
  const std::string text = to_toml(o);
  EXPECT_NE(text.find("targets = \"none\""), std::string::npos);
  EXPECT_NE(text.find("mode = \"recorded\""), std::string::npos);
  EXPECT_EQ(to_toml(parse_train_options(text, "round trip")), text);
  TrainOptions s;
  set_train_option_assignment(&s, "joint.activation=linear", "cli");  // bare word
  EXPECT_EQ(s.joint.activation, runtime::Activation::kLinear);
  EXPECT_EQ(get_train_option(s, "joint.activation"), "\"linear\"");
  std::string e = error_of([] { parse_train_options("[marker]\nactivation = \"tanh\"\n", "f.toml"); });
  EXPECT_NE(e.find("f.toml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("marker.activation"), std::string::npos) << e;
  e = error_of([] { parse_train_options("[data]\ntargets = 3\n", "f.toml"); });
  EXPECT_NE(e.find("a string"), std::string::npos) << e;
  // Per-network structs: the joint predictor has no occlusion or mask settings.
  EXPECT_NE(error_of([&] { set_train_option(&s, "joint.occlusion.mode", "none", "cli"); })
                .find("unknown option key"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_train_option(&s, "joint.mask_inputs", "true", "cli"); })
                .find("unknown option key"),
            std::string::npos);
}

TEST(OptionEnums, ShippedConfigsLoadUnchanged) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(testing::config_path("train"))) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    const TrainOptions o = load_train_options(e.path().string());
    EXPECT_EQ(to_toml(parse_train_options(to_toml(o), "round trip")), to_toml(o));
    ++n;
  }
  EXPECT_GE(n, 3);
}

}  // namespace
}  // namespace fingertrack::learn
