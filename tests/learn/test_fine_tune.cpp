// train --init RUN: fine-tuning starts from a run's best weights and keeps its
// normalization; frozen layers stay bit-identical; the fine-tuning learning rate is used.
#include <gtest/gtest.h>

#include <regex>

#include "fingertrack/core/files.h"
#include "fingertrack/learn/train_run.h"
#include "fingertrack/learn/trainer.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

struct PretrainedRun {
  TempDir dir;
  std::string manifest, run;
  PretrainedRun() {
    manifest = testing::write_small_dataset(dir.file(""), 200);
    run = dir.file("pretrained");
    TrainRequest r;
    r.dataset = manifest;
    r.out = run;
    r.options = testing::tiny_options();
    r.options.trainer.max_epochs = 2;
    run_training(r);
  }
};

const PretrainedRun& pretrained() {
  static const PretrainedRun* p = new PretrainedRun();
  return *p;
}

TrainRequest fine_tune_request(const std::string& out) {
  TrainRequest r;
  r.dataset = pretrained().manifest;
  r.out = out;
  r.options = testing::tiny_options();
  r.options.seed = 7;
  r.options.trainer.max_epochs = 2;
  r.options.fine_tune.init = pretrained().run;
  return r;
}

bool same(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.array() == b.array()).all();
}

bool same_norm(const runtime::Normalization& a, const runtime::Normalization& b) {
  return same(a.input_mean, b.input_mean) && same(a.input_std, b.input_std) &&
         same(a.output_mean, b.output_mean) && same(a.output_std, b.output_std);
}

TEST(FineTune, StartsFromTheRunKeepsItsNormalizationAndFreezesLayers) {
  TempDir tmp;
  TrainRequest r = fine_tune_request(tmp.file("tuned"));
  r.options.fine_tune.lr = 2.5e-4;
  r.options.fine_tune.freeze_layers = 1;
  // A setting the kept statistics make irrelevant: the init's normalization is used anyway.
  r.options.joint.shared_output_scale = false;
  const TrainRunSummary s = run_training(r);
  ASSERT_EQ(s.models.size(), 2u);
  for (const ModelTrainSummary& m : s.models) {
    const std::string kind = to_string(m.kind);
    SCOPED_TRACE(kind);
    EXPECT_EQ(m.init, pretrained().run + "/" + kind + "/best.pt");
    ASSERT_FALSE(m.log.empty());
    EXPECT_DOUBLE_EQ(m.log.front().lr, 2.5e-4);  // the fine-tuning rate, not trainer.lr
    const ModelCheckpoint before = read_model_checkpoint(pretrained().run + "/" + kind + "/best.pt");
    const ModelCheckpoint after = read_model_checkpoint(r.out + "/" + kind + "/best.pt");
    EXPECT_TRUE(same_norm(before.norm, after.norm));
    ASSERT_EQ(std::get<runtime::Mlp>(before.net).layers.size(), std::get<runtime::Mlp>(after.net).layers.size());
    // Layer 0 frozen: bit-identical; the others trained.
    EXPECT_TRUE(same(std::get<runtime::Mlp>(before.net).layers[0].W, std::get<runtime::Mlp>(after.net).layers[0].W));
    EXPECT_TRUE(same(std::get<runtime::Mlp>(before.net).layers[0].b, std::get<runtime::Mlp>(after.net).layers[0].b));
    for (size_t i = 1; i < std::get<runtime::Mlp>(after.net).layers.size(); ++i)
      EXPECT_FALSE(same(std::get<runtime::Mlp>(before.net).layers[i].W, std::get<runtime::Mlp>(after.net).layers[i].W)) << "layer " << i;
  }
  EXPECT_NE(s.report().find("fine-tuned from"), std::string::npos) << s.report();
  // The run's config says where it started (absolute), and parses back.
  const TrainOptions saved = load_train_options(r.out + "/config.toml");
  EXPECT_EQ(saved.fine_tune.init, pretrained().run);
  EXPECT_EQ(saved.fine_tune.freeze_layers, 1);
}

TEST(FineTune, WithoutFreezingEveryLayerMovesAndTheStartIsNotRandom) {
  TempDir tmp;
  TrainRequest r = fine_tune_request(tmp.file("tuned"));
  r.models = "joint";
  r.options.trainer.max_epochs = 1;
  const TrainRunSummary s = run_training(r);
  ASSERT_EQ(s.models.size(), 1u);
  EXPECT_DOUBLE_EQ(s.models[0].log.front().lr, r.options.trainer.lr);  // fine_tune.lr = 0
  const ModelCheckpoint before = read_model_checkpoint(pretrained().run + "/joint/best.pt");
  const ModelCheckpoint after = read_model_checkpoint(r.out + "/joint/best.pt");
  for (size_t i = 0; i < std::get<runtime::Mlp>(after.net).layers.size(); ++i)
    EXPECT_FALSE(same(std::get<runtime::Mlp>(before.net).layers[i].W, std::get<runtime::Mlp>(after.net).layers[i].W)) << "layer " << i;
  // One epoch from the pre-trained weights stays far closer to them than a scratch run of
  // another seed: the start was the run, not a random draw.
  TrainRequest scratch = r;
  scratch.out = tmp.file("scratch");
  scratch.options.fine_tune.init.clear();
  run_training(scratch);
  const ModelCheckpoint fresh = read_model_checkpoint(scratch.out + "/joint/best.pt");
  const float moved = (std::get<runtime::Mlp>(after.net).layers[0].W - std::get<runtime::Mlp>(before.net).layers[0].W).norm();
  const float random = (std::get<runtime::Mlp>(fresh.net).layers[0].W - std::get<runtime::Mlp>(before.net).layers[0].W).norm();
  EXPECT_LT(moved, 0.5f * random);
}

TEST(FineTune, RefusesAnotherLayoutOrNetworkBeforeWritingAnything) {
  TempDir tmp;
  // Another network shape.
  TrainRequest r = fine_tune_request(tmp.file("tuned"));
  r.options.joint.hidden = {8, 8};
  std::string e = error_of([&] { run_training(r); });
  EXPECT_NE(e.find("same network"), std::string::npos) << e;
  EXPECT_NE(e.find("27-16-16-26"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_FALSE(core::path_exists(r.out));
  // Another marker layout: a copy of the run whose run.toml names another first marker.
  const std::string copy = tmp.file("renamed");
  std::filesystem::copy(pretrained().run, copy, std::filesystem::copy_options::recursive);
  const std::string first = testing::reference_hand().marker_names().front();
  std::string run_toml = core::read_text_file(copy + "/run.toml");
  run_toml = std::regex_replace(run_toml, std::regex("'" + first + "'|\"" + first + "\""),
                                "\"OTHER\"", std::regex_constants::format_first_only);
  core::write_text_file_atomic(copy + "/run.toml", run_toml);
  r = fine_tune_request(tmp.file("tuned"));
  r.options.fine_tune.init = copy;
  e = error_of([&] { run_training(r); });
  EXPECT_NE(e.find("another marker layout"), std::string::npos) << e;
  EXPECT_NE(e.find("OTHER"), std::string::npos) << e;
  EXPECT_FALSE(core::path_exists(r.out));
  // A run without the requested model; not a run at all; the init run as output.
  std::filesystem::remove_all(copy + "/joint");
  std::filesystem::copy_file(pretrained().run + "/run.toml", copy + "/run.toml",
                             std::filesystem::copy_options::overwrite_existing);
  e = error_of([&] { run_training(r); });
  EXPECT_NE(e.find("has no trained joint predictor"), std::string::npos) << e;
  r.options.fine_tune.init = tmp.path();
  EXPECT_NE(error_of([&] { run_training(r); }).find("not a training run"), std::string::npos);
  r.options.fine_tune.init = copy;
  r.out = copy;
  r.force = true;
  EXPECT_NE(error_of([&] { run_training(r); }).find("--init"), std::string::npos);
}

TEST(FineTune, OptionsAreCheckedAndBoundToTheConfig) {
  TrainOptions o = testing::tiny_options();
  set_train_option_assignment(&o, "fine_tune.lr=1e-4", "cli");
  EXPECT_NE(error_of([&] { o.validate("cli"); }).find("fine_tune.init is empty"), std::string::npos);
  set_train_option_assignment(&o, "fine_tune.init=runs/pre", "cli");
  EXPECT_NO_THROW(o.validate("cli"));
  o.fine_tune.freeze_layers = 2;  // the marker network {16} has 2 dense layers
  EXPECT_NE(error_of([&] { o.validate("cli"); }).find("at least its output layer"), std::string::npos);
  o.fine_tune.freeze_layers = -1;
  EXPECT_NE(error_of([&] { o.validate("cli"); }).find("freeze_layers = -1"), std::string::npos);
  o.fine_tune.freeze_layers = 1;
  const TrainOptions back = parse_train_options(to_toml(o), "round trip");
  EXPECT_EQ(back.fine_tune.init, "runs/pre");
  EXPECT_DOUBLE_EQ(back.fine_tune.lr, 1e-4);
  EXPECT_EQ(back.fine_tune.freeze_layers, 1);
  const TrainOptions file = parse_train_options(
      "[fine_tune]\ninit = \"runs/pre\"\nlr = 3e-5\nfreeze_layers = 1\n", "ft.toml");
  EXPECT_DOUBLE_EQ(file.fine_tune.lr, 3e-5);
}

}  // namespace
}  // namespace fingertrack::learn
