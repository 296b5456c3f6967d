#include "fingertrack/learn/train_options.h"

#include <gtest/gtest.h>

#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::config_path;
using testing::error_of;

TEST(TrainOptions, DefaultsAreTheReference) {
  const TrainOptions o;
  EXPECT_NO_THROW(o.validate("defaults"));
  EXPECT_EQ(o.marker.hidden, (std::vector<int>{200, 150, 200}));
  EXPECT_EQ(o.joint.hidden, (std::vector<int>{200, 200, 200}));
  EXPECT_EQ(o.joint.dropout, (std::vector<double>{0.1, 0.1, 0.0}));
  EXPECT_DOUBLE_EQ(o.trainer.lr, 1e-3);
  EXPECT_EQ(o.trainer.batch_size, 32);
  EXPECT_EQ(o.trainer.lr_patience, 5);
  EXPECT_EQ(o.trainer.early_stop_patience, 11);
  EXPECT_DOUBLE_EQ(o.trainer.lr_factor, 0.5);
  EXPECT_EQ(o.marker.occlusion.counts.size(), 4u);
  EXPECT_DOUBLE_EQ(o.marker.occlusion.counts.at(1), 0.70);
  EXPECT_EQ(o.threads, 2);
  EXPECT_EQ(o.data.targets, TargetSource::kFused);
  EXPECT_FALSE(o.joint.shape.enabled);  // shape augmentation is not in the reference
  EXPECT_TRUE(o.joint.shared_output_scale);  // the reference's angle / 180 deg
  EXPECT_FALSE(o.marker.shared_output_scale);
  EXPECT_DOUBLE_EQ(o.joint.shape.length_scale_sd, 0.05);
}

TEST(TrainOptions, ShapeAugmentKeysAreBoundAndValidated) {
  TrainOptions o;
  set_train_option_assignment(&o, "joint.shape_augment=true", "cli");
  set_train_option_assignment(&o, "joint.length_scale_sd=0.07", "cli");
  set_train_option_assignment(&o, "joint.width_scale_sd=0", "cli");
  set_train_option_assignment(&o, "joint.per_finger_scale_sd=0.03", "cli");
  EXPECT_TRUE(o.joint.shape.enabled);
  EXPECT_DOUBLE_EQ(o.joint.shape.length_scale_sd, 0.07);
  EXPECT_DOUBLE_EQ(o.joint.shape.width_scale_sd, 0.0);
  EXPECT_NO_THROW(o.validate("cli"));
  const TrainOptions back = parse_train_options(to_toml(o), "resolved");
  EXPECT_TRUE(back.joint.shape.enabled);
  EXPECT_DOUBLE_EQ(back.joint.shape.per_finger_scale_sd, 0.03);
  EXPECT_NE(error_of([] {
              parse_train_options("[joint]\nshape_augment = true\nlength_scale_sd = 0.5\n", "f.toml");
            }).find("joint.length_scale_sd"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_train_options("[joint]\nwidth_scale_sd = -0.01\n", "f.toml"); })
                .find("joint.width_scale_sd"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_train_option(&o, "joint.shape_augment", "1", "cli"); })
                .find("joint.shape_augment"),
            std::string::npos);
  // Marker-only keys stay marker-only and the shape keys joint-only.
  EXPECT_NE(error_of([&] { set_train_option(&o, "marker.shape_augment", "true", "cli"); })
                .find("marker.shape_augment"),
            std::string::npos);
}

TEST(TrainOptions, ReferenceConfigEqualsTheDefaults) {
  const TrainOptions file = load_train_options(config_path("train/reference.toml"));
  EXPECT_EQ(to_toml(file), to_toml(TrainOptions()));
}

TEST(TrainOptions, QuickConfigLoads) {
  const TrainOptions q = load_train_options(config_path("train/quick.toml"));
  EXPECT_EQ(q.joint.hidden, (std::vector<int>{128, 128}));
  EXPECT_EQ(q.trainer.max_epochs, 40);
  EXPECT_DOUBLE_EQ(q.trainer.lr, 1e-3);  // not listed: reference value
}

// best.toml documents that it keeps the reference architecture and changes only the
// occlusion mixture, the mask inputs, the marker dropout and the epoch limit, and turns on
// the joint predictor's shape augmentation.
TEST(TrainOptions, BestConfigKeepsTheReferenceArchitecture) {
  const TrainOptions b = load_train_options(config_path("train/best.toml"));
  const TrainOptions r;
  EXPECT_EQ(b.marker.hidden, r.marker.hidden);
  EXPECT_EQ(b.joint.hidden, r.joint.hidden);
  EXPECT_EQ(b.joint.dropout, r.joint.dropout);
  EXPECT_TRUE(b.marker.inputs.marker_input_mask);
  EXPECT_EQ(b.marker.occlusion.mode, OcclusionMode::kCounts);
  EXPECT_EQ(b.marker.occlusion.counts.rbegin()->first, 6);
  EXPECT_DOUBLE_EQ(b.trainer.lr, r.trainer.lr);
  EXPECT_EQ(b.trainer.batch_size, r.trainer.batch_size);
  EXPECT_TRUE(b.joint.shape.enabled);
  EXPECT_NO_THROW(b.validate("best.toml"));
}

// gru.toml is the recurrent recipe the README measures: what its header says it is.
TEST(TrainOptions, GruConfigIsTheDocumentedRecurrentRecipe) {
  const TrainOptions g = load_train_options(config_path("train/gru.toml"));
  EXPECT_EQ(g.marker.kind, runtime::NetKind::kGru);
  EXPECT_EQ(g.marker.hidden, (std::vector<int>{128}));
  EXPECT_EQ(g.marker.head, (std::vector<int>{200, 200}));
  EXPECT_TRUE(g.marker.head_sees_inputs);
  EXPECT_DOUBLE_EQ(g.marker.sequence.length_s, 3.2);  // 192 frames at 60 Hz (test_sequence)
  EXPECT_EQ(g.marker.sequence.length, 0);
  EXPECT_DOUBLE_EQ(g.marker.sequence.burn_in_s, 0.1333);
  EXPECT_EQ(g.marker.sequence.burn_in, 0);
  EXPECT_EQ(g.marker.sequence.windows_per_epoch, 1696);
  EXPECT_EQ(g.trainer.max_epochs, 130);
  EXPECT_EQ(g.trainer.batch_size, 32);
  EXPECT_NO_THROW(g.validate("gru.toml"));
}

TEST(TrainOptions, ResolvedConfigRoundTrips) {
  TrainOptions o;
  o.seed = 77;
  o.marker.occlusion.counts = {{0, 0.5}, {2, 0.25}};
  o.marker.occlusion.protected_markers = {"LEHAL"};
  o.joint.hidden = {64, 32};
  o.joint.dropout = {0.2, 0.0};
  o.trainer.lr = 3.5e-4;
  o.output.python = "/opt/py \"x\"";
  const std::string text = to_toml(o);
  const TrainOptions back = parse_train_options(text, "resolved");
  EXPECT_EQ(to_toml(back), text);
  EXPECT_EQ(back.seed, 77u);
  EXPECT_EQ(back.marker.occlusion.counts.at(2), 0.25);
  EXPECT_EQ(back.output.python, "/opt/py \"x\"");
}

// The window in frames or in seconds: one key of each pair; a later source (--set over the
// config) replaces the other, one source giving both is refused.
TEST(TrainOptions, SequenceLengthInFramesOrSeconds) {
  TrainOptions o = parse_train_options("[marker.sequence]\nlength_s = 2.5\nburn_in_s = 0.2\n", "s.toml");
  EXPECT_EQ(o.marker.sequence.length, 0);  // the default 64 frames cleared
  EXPECT_EQ(o.marker.sequence.burn_in, 0);
  EXPECT_EQ(to_toml(parse_train_options(to_toml(o), "resolved")), to_toml(o));
  set_train_option(&o, "marker.sequence.length", "100", "cli");
  EXPECT_EQ(o.marker.sequence.length, 100);
  EXPECT_EQ(o.marker.sequence.length_s, 0.0);
  EXPECT_DOUBLE_EQ(o.marker.sequence.burn_in_s, 0.2);
  std::string msg = error_of([] { parse_train_options("[marker.sequence]\nlength = 100\nlength_s = 2.0\n", "b.toml"); });
  EXPECT_NE(msg.find("b.toml:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'marker.sequence.length_s' and 'marker.sequence.length' are both set"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[marker.sequence]\nburn_in_s = 0.1\nburn_in = 4\n", "c.toml"); });
  EXPECT_NE(msg.find("are both set"), std::string::npos) << msg;
  msg = error_of([] {
    resolve_train_options(config_path("train/gru.toml"),
                          {"marker.sequence.length=100", "marker.sequence.length_s = 2"});
  });
  EXPECT_NE(msg.find("--set marker.sequence.length and --set marker.sequence.length_s are both given"),
            std::string::npos) << msg;
  // A value the checks refuse names the file and the command line, either may have set it.
  msg = error_of([] { resolve_train_options(config_path("train/quick.toml"), {"trainer.lr=-1"}); });
  EXPECT_NE(msg.find(config_path("train/quick.toml") + " with the command line's --set / flags: trainer.lr = -1"),
            std::string::npos)
      << msg;
  const TrainOptions g = resolve_train_options(config_path("train/gru.toml"), {"marker.sequence.length=320"});
  EXPECT_EQ(g.marker.sequence.length, 320);
  EXPECT_EQ(g.marker.sequence.length_s, 0.0);
}

TEST(TrainOptions, UnknownKeyIsRejectedWithFileLineAndKey) {
  const std::string msg = error_of([] {
    parse_train_options("seed = 3\n[trainer]\nlrr = 0.1\n", "my.toml");
  });
  EXPECT_NE(msg.find("my.toml:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("trainer.lrr"), std::string::npos) << msg;
  EXPECT_NE(error_of([] { parse_train_options("[bogus]\nx = 1\n", "f"); }).find("bogus"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_train_options("[marker.occlusion]\nmod = 1\n", "f"); })
                .find("marker.occlusion.mod"),
            std::string::npos);
}

TEST(TrainOptions, WrongTypesAndValuesNameTheField) {
  std::string msg = error_of([] { parse_train_options("[trainer]\nlr = \"fast\"\n", "f.toml"); });
  EXPECT_NE(msg.find("trainer.lr"), std::string::npos) << msg;
  EXPECT_NE(msg.find("a number"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[joint]\nhidden = [10, 10]\n", "f.toml"); });
  EXPECT_NE(msg.find("joint.dropout"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[trainer]\nbatch_size = 0\n", "f.toml"); });
  EXPECT_NE(msg.find("trainer.batch_size = 0"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[marker.occlusion]\nmin_visible = 2\n", "f.toml"); });
  EXPECT_NE(msg.find("min_visible = 2"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[marker.occlusion]\ncounts = { x = 1.0 }\n", "f.toml"); });
  EXPECT_NE(msg.find("'x'"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[data]\ntargets = \"fusd\"\n", "f.toml"); });
  EXPECT_NE(msg.find("fusd"), std::string::npos) << msg;
  msg = error_of([] { parse_train_options("[trainer\n", "broken.toml"); });
  EXPECT_NE(msg.find("broken.toml"), std::string::npos) << msg;
}

TEST(TrainOptions, SetOptionUsesTheSameKeys) {
  TrainOptions o;
  set_train_option(&o, "trainer.lr", "3e-4", "cli");
  EXPECT_DOUBLE_EQ(o.trainer.lr, 3e-4);
  set_train_option_assignment(&o, "data.targets=truth", "cli");  // bare word = string
  EXPECT_EQ(o.data.targets, TargetSource::kTruth);
  set_train_option_assignment(&o, "joint.hidden = [8, 8]", "cli");
  EXPECT_EQ(o.joint.hidden, (std::vector<int>{8, 8}));
  set_train_option(&o, "trainer.max_epochs", "7", "cli");
  EXPECT_EQ(get_train_option(o, "trainer.max_epochs"), "7");
  EXPECT_NE(error_of([&] { set_train_option(&o, "trainer.nope", "1", "cli"); }).find("trainer.nope"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_train_option(&o, "trainer.lr", "abc", "cli"); }).find("trainer.lr"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_train_option_assignment(&o, "novalue", "cli"); }).find("KEY=VALUE"),
            std::string::npos);
}

TEST(TrainOptions, EveryKeyIsDocumentedAndInTheResolvedConfig) {
  const std::string text = to_toml(TrainOptions());
  for (const OptionKey& k : train_option_keys()) {
    EXPECT_FALSE(k.doc.empty()) << k.key;
    const std::string leaf = k.key.substr(k.key.rfind('.') + 1);
    EXPECT_NE(text.find("\n" + leaf + " = "), std::string::npos) << k.key;
  }
}

}  // namespace
}  // namespace fingertrack::learn
