#include "fingertrack/learn/trainer.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>

#include "fingertrack/core/files.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

const TrainingSet& dataset() {
  static TempDir* dir = new TempDir();
  static const TrainingSet ds = [] {
    testing::write_small_dataset(dir->path());
    DataOptions d;
    d.targets = TargetSource::kTruth;
    return load_training_set(dir->path(), d);
  }();
  return ds;
}

bool same_weights(const runtime::Mlp& a, const runtime::Mlp& b) {
  if (a.layers.size() != b.layers.size()) return false;
  for (size_t i = 0; i < a.layers.size(); ++i)
    if (a.layers[i].W != b.layers[i].W || a.layers[i].b != b.layers[i].b) return false;
  return true;
}

TEST(Trainer, WritesCheckpointsLogAndFigures) {
  TempDir dir;
  TrainOptions o = testing::tiny_options();
  const ModelTrainSummary s = train_model(ModelRole::kJoint, dataset(), o, dir.file("joint"), false);
  EXPECT_EQ(s.epochs, 4);
  EXPECT_EQ(s.stop_reason, "max epochs");
  EXPECT_TRUE(s.finished);
  EXPECT_EQ(s.architecture, "27-16-16-26");
  EXPECT_EQ(s.train_samples, dataset().train.frames);
  EXPECT_GT(s.samples_per_second, 0.0);
  ASSERT_EQ(s.log.size(), 4u);
  EXPECT_LT(s.log.back().train_loss, s.log.front().train_loss);  // it learns
  for (const char* f : {"best.pt", "last.pt", "log.csv"}) EXPECT_TRUE(core::path_exists(dir.file("joint/") + f)) << f;
  const std::string csv = core::read_text_file(dir.file("joint/log.csv"));
  EXPECT_EQ(csv.rfind("epoch,train_loss,val_loss,val_rmse_rad,val_rmse_deg,lr,seconds\n", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(s.figures.unit, "deg");
  EXPECT_EQ(s.figures.what, "joint angles");
  EXPECT_EQ(s.figures.count, dataset().val.frames * 26);
  EXPECT_TRUE(std::isfinite(s.figures.rmse));
  EXPECT_LE(s.figures.mae, s.figures.rmse);
  // The best checkpoint's RMSE is the logged one of its epoch.
  EXPECT_NEAR(s.log[size_t(s.best_epoch - 1)].val_rmse_report, s.figures.rmse, 1e-6 * s.figures.rmse + 1e-9);
  // The Eigen (export) path gives the same figures as torch.
  const ModelCheckpoint c = read_model_checkpoint(dir.file("joint/best.pt"));
  EXPECT_EQ(c.epoch, s.best_epoch);
  EXPECT_EQ(c.kind, ModelRole::kJoint);
  EXPECT_EQ(c.norm.input_mean.size(), 27);
  const ValidationFigures f = validate_checkpoint(c, dataset(), o);
  EXPECT_NEAR(f.rmse, s.figures.rmse, 1e-4 * s.figures.rmse);
  EXPECT_NEAR(f.mae, s.figures.mae, 1e-4 * s.figures.mae);
}

// A shared output scale: one standard deviation for every angle, the RMS of the per-angle
// ones, so the normalized validation loss is the mean squared angle error over that scale.
TEST(Trainer, SharedOutputScaleWeighsEveryAngleAlike) {
  TempDir per, shared;
  TrainOptions o = testing::tiny_options();
  o.joint.shared_output_scale = false;
  train_model(ModelRole::kJoint, dataset(), o, per.path(), false);
  o.joint.shared_output_scale = true;
  const ModelTrainSummary s = train_model(ModelRole::kJoint, dataset(), o, shared.path(), false);
  const ModelCheckpoint a = read_model_checkpoint(per.file("best.pt"));
  const ModelCheckpoint b = read_model_checkpoint(shared.file("best.pt"));
  ASSERT_EQ(a.norm.output_std.size(), 26);
  ASSERT_EQ(b.norm.output_std.size(), 26);
  EXPECT_GT(a.norm.output_std.maxCoeff(), 1.5f * a.norm.output_std.minCoeff());  // they differ
  const float rms = std::sqrt(a.norm.output_std.array().square().mean());
  for (int k = 0; k < 26; ++k) EXPECT_NEAR(b.norm.output_std[k], rms, 1e-5f * rms) << k;
  EXPECT_EQ(b.norm.output_mean, a.norm.output_mean);  // centring is unchanged
  // val loss (normalized MSE) = (val RMSE in rad / scale)^2 for the logged best epoch.
  const auto& e = s.log[size_t(s.best_epoch - 1)];
  EXPECT_NEAR(e.val_loss, std::pow(e.val_rmse / rms, 2.0), 1e-3 * e.val_loss);
}

TEST(Trainer, MarkerFiguresAreOnTheOccludedMarkers) {
  TempDir dir;
  TrainOptions o = testing::tiny_options();
  o.marker.inputs.marker_input_mask = true;
  const ModelTrainSummary s = train_model(ModelRole::kMarker, dataset(), o, dir.path(), false);
  EXPECT_EQ(s.architecture, "36-16-27");
  EXPECT_EQ(s.figures.what, "occluded markers");
  EXPECT_EQ(s.figures.unit, "cm");
  // About 1.48 occluded markers per sample under the reference distribution.
  EXPECT_GT(s.figures.count, dataset().val.frames);
  EXPECT_LT(s.figures.count, 2 * dataset().val.frames);
  const ModelCheckpoint c = read_model_checkpoint(dir.file("best.pt"));
  EXPECT_TRUE(c.marker_options.marker_input_mask);
  const ValidationFigures f = validate_checkpoint(c, dataset(), o);
  EXPECT_EQ(f.count, s.figures.count);
  EXPECT_NEAR(f.rmse, s.figures.rmse, 1e-4 * s.figures.rmse);
}

TEST(Trainer, SameConfigAndSeedGiveTheSameWeights) {
  TempDir a, b, c;
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 2;
  for (ModelRole kind : {ModelRole::kMarker, ModelRole::kJoint}) {
    const std::string k = to_string(kind);
    train_model(kind, dataset(), o, a.file(k), false);
    train_model(kind, dataset(), o, b.file(k), false);
    TrainOptions other = o;
    other.seed = 2;
    train_model(kind, dataset(), other, c.file(k), false);
    const runtime::Mlp wa = std::get<runtime::Mlp>(read_model_checkpoint(a.file(k + "/last.pt")).net);
    EXPECT_TRUE(same_weights(wa, std::get<runtime::Mlp>(read_model_checkpoint(b.file(k + "/last.pt")).net))) << k;
    EXPECT_FALSE(same_weights(wa, std::get<runtime::Mlp>(read_model_checkpoint(c.file(k + "/last.pt")).net))) << k;
  }
}

TEST(Trainer, ResumeEndsWithTheSameWeightsAsAnUninterruptedRun) {
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 6;
  o.trainer.lr_patience = 1;  // exercise the plateau counter across the interruption
  o.trainer.min_delta = 1e-3;
  for (ModelRole kind : {ModelRole::kMarker, ModelRole::kJoint}) {
    TempDir full, split;
    const ModelTrainSummary a = train_model(kind, dataset(), o, full.path(), false);
    TrainHooks stop_after_3;
    stop_after_3.after_epoch = [](const EpochRecord& r) { return r.epoch < 3; };
    const ModelTrainSummary b1 = train_model(kind, dataset(), o, split.path(), false, stop_after_3);
    EXPECT_FALSE(b1.finished);
    EXPECT_EQ(b1.stop_reason, "interrupted");
    EXPECT_EQ(b1.epochs, 3);
    const ModelTrainSummary b2 = train_model(kind, dataset(), o, split.path(), true);
    EXPECT_TRUE(b2.resumed);
    EXPECT_EQ(b2.start_epoch, 3);
    EXPECT_EQ(b2.epochs, a.epochs);
    EXPECT_EQ(b2.stop_reason, a.stop_reason);
    EXPECT_TRUE(same_weights(std::get<runtime::Mlp>(read_model_checkpoint(full.file("last.pt")).net),
                             std::get<runtime::Mlp>(read_model_checkpoint(split.file("last.pt")).net)))
        << to_string(kind);
    EXPECT_TRUE(same_weights(std::get<runtime::Mlp>(read_model_checkpoint(full.file("best.pt")).net),
                             std::get<runtime::Mlp>(read_model_checkpoint(split.file("best.pt")).net)));
    ASSERT_EQ(b2.log.size(), a.log.size());
    for (size_t i = 0; i < a.log.size(); ++i) {
      EXPECT_EQ(a.log[i].train_loss, b2.log[i].train_loss) << i;
      EXPECT_EQ(a.log[i].val_loss, b2.log[i].val_loss) << i;
      EXPECT_EQ(a.log[i].lr, b2.log[i].lr) << i;
    }
    // A finished model is not trained again.
    const ModelTrainSummary again = train_model(kind, dataset(), o, split.path(), true);
    EXPECT_EQ(again.epochs, a.epochs);
    EXPECT_EQ(again.start_epoch, a.epochs);
  }
}

// Shape augmentation (joint predictor): changes the training batches, never the validation
// set, is deterministic for a seed and resumes to the same weights.
TEST(Trainer, ShapeAugmentTrainsOnScaledHandsAndValidatesOnTheRecordedOnes) {
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 4;
  o.trainer.lr_patience = 1;
  TrainOptions s = o;
  s.joint.shape.enabled = true;
  s.joint.shape.length_scale_sd = 0.08;
  TempDir plain, a, b, split;
  const ModelTrainSummary p = train_model(ModelRole::kJoint, dataset(), o, plain.path(), false);
  const ModelTrainSummary ra = train_model(ModelRole::kJoint, dataset(), s, a.path(), false);
  const ModelTrainSummary rb = train_model(ModelRole::kJoint, dataset(), s, b.path(), false);
  ASSERT_EQ(p.log.size(), ra.log.size());
  EXPECT_NE(p.log[0].train_loss, ra.log[0].train_loss);  // the batches were augmented
  EXPECT_EQ(p.val_samples, ra.val_samples);
  const runtime::Mlp wa = std::get<runtime::Mlp>(read_model_checkpoint(a.file("last.pt")).net);
  EXPECT_TRUE(same_weights(wa, std::get<runtime::Mlp>(read_model_checkpoint(b.file("last.pt")).net)));
  EXPECT_FALSE(same_weights(wa, std::get<runtime::Mlp>(read_model_checkpoint(plain.file("last.pt")).net)));
  // The trainer's validation figures are those of the unaugmented val split.
  const ModelCheckpoint c = read_model_checkpoint(a.file("best.pt"));
  const ValidationFigures f = validate_checkpoint(c, dataset(), s);
  EXPECT_EQ(f.count, ra.figures.count);
  EXPECT_NEAR(f.rmse, ra.figures.rmse, 1e-4 * ra.figures.rmse);
  EXPECT_NEAR(f.mae, ra.figures.mae, 1e-4 * ra.figures.mae);
  // Resume equivalence.
  TrainHooks stop_after_2;
  stop_after_2.after_epoch = [](const EpochRecord& r) { return r.epoch < 2; };
  train_model(ModelRole::kJoint, dataset(), s, split.path(), false, stop_after_2);
  const ModelTrainSummary r2 = train_model(ModelRole::kJoint, dataset(), s, split.path(), true);
  EXPECT_TRUE(r2.resumed);
  EXPECT_TRUE(same_weights(wa, std::get<runtime::Mlp>(read_model_checkpoint(split.file("last.pt")).net)));
  ASSERT_EQ(r2.log.size(), ra.log.size());
  for (size_t i = 0; i < ra.log.size(); ++i) EXPECT_EQ(r2.log[i].train_loss, ra.log[i].train_loss);
}

TEST(Trainer, ResumeRefusesAnotherNetworkOrDataset) {
  TempDir dir;
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 1;
  train_model(ModelRole::kJoint, dataset(), o, dir.path(), false);
  o.trainer.max_epochs = 2;
  TrainOptions wider = o;
  wider.joint.hidden = {32, 16};
  std::string msg = error_of([&] { train_model(ModelRole::kJoint, dataset(), wider, dir.path(), true); });
  EXPECT_NE(msg.find("27-16-16-26"), std::string::npos) << msg;
  TrainingSet fewer = dataset();
  fewer.sessions[0].used -= 1;
  msg = error_of([&] { train_model(ModelRole::kJoint, fewer, o, dir.path(), true); });
  EXPECT_NE(msg.find("dataset changed"), std::string::npos) << msg;
}

TEST(Trainer, EarlyStopAndLearningRateOnPlateau) {
  TempDir dir;
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 50;
  o.trainer.min_delta = 1e9;  // nothing counts as an improvement after the first epoch
  o.trainer.lr_patience = 2;
  o.trainer.early_stop_patience = 5;
  const ModelTrainSummary s = train_model(ModelRole::kJoint, dataset(), o, dir.path(), false);
  EXPECT_EQ(s.stop_reason, "early stop");
  EXPECT_EQ(s.epochs, 1 + 5);
  EXPECT_EQ(s.best_epoch, 1);
  ASSERT_EQ(s.log.size(), 6u);
  // Epochs 2, 3 without improvement -> halved for epoch 4; 4, 5 -> halved for epoch 6.
  EXPECT_DOUBLE_EQ(s.log[0].lr, 1e-3);
  EXPECT_DOUBLE_EQ(s.log[2].lr, 1e-3);
  EXPECT_DOUBLE_EQ(s.log[3].lr, 5e-4);
  EXPECT_DOUBLE_EQ(s.log[5].lr, 2.5e-4);
}

TEST(Trainer, NanLossStopsNamingEpochAndBatchAndKeepsTheCheckpoint) {
  TempDir dir;
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 2;
  train_model(ModelRole::kJoint, dataset(), o, dir.path(), false);
  const std::string before = core::read_text_file(dir.file("last.pt"));
  TrainingSet bad = dataset();
  bad.train.angles[size_t(5 * 26 + 3)] = std::numeric_limits<float>::quiet_NaN();
  o.trainer.max_epochs = 4;
  const std::string msg = error_of([&] { train_model(ModelRole::kJoint, bad, o, dir.path(), true); });
  EXPECT_NE(msg.find("NaN at epoch 3, batch "), std::string::npos) << msg;
  EXPECT_NE(msg.find("epoch 2) is kept"), std::string::npos) << msg;
  EXPECT_EQ(core::read_text_file(dir.file("last.pt")), before);
  EXPECT_EQ(read_model_checkpoint(dir.file("last.pt")).epoch, 2);
  // From scratch: nothing to keep, and it says so.
  TempDir fresh;
  const std::string msg1 = error_of([&] { train_model(ModelRole::kJoint, bad, o, fresh.path(), false); });
  EXPECT_NE(msg1.find("NaN at epoch 1"), std::string::npos) << msg1;
  EXPECT_NE(msg1.find("no checkpoint was written"), std::string::npos) << msg1;
}

TEST(Trainer, FailedCheckpointWriteKeepsThePreviousOne) {
  TempDir dir;
  TrainOptions o = testing::tiny_options();
  o.trainer.max_epochs = 1;
  train_model(ModelRole::kJoint, dataset(), o, dir.path(), false);
  const std::string before = core::read_text_file(dir.file("last.pt"));
  const std::string best_before = core::read_text_file(dir.file("best.pt"));
  ASSERT_GT(best_before.size(), 4096u);
  // A file size limit makes every write past 4 KiB fail, as a full disk would.
  struct rlimit old_limit;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  auto old_handler = signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old_limit;
  small.rlim_cur = 4096;
  o.trainer.max_epochs = 2;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string msg;
  try {
    train_model(ModelRole::kJoint, dataset(), o, dir.path(), true);
    msg = "(no error)";
  } catch (const std::exception& e) {
    msg = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, old_handler);
  EXPECT_NE(msg.find("checkpoint not written"), std::string::npos) << msg;
  EXPECT_NE(msg.find("previous checkpoint is kept"), std::string::npos) << msg;
  EXPECT_EQ(core::read_text_file(dir.file("last.pt")), before);
  EXPECT_EQ(core::read_text_file(dir.file("best.pt")), best_before);
  EXPECT_EQ(read_model_checkpoint(dir.file("last.pt")).epoch, 1);
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(Trainer, BadCheckpointFilesAreInputErrors) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("junk.pt"), "not a torch archive");
  EXPECT_NE(error_of([&] { read_model_checkpoint(dir.file("junk.pt")); }).find("not a fingertrack checkpoint"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_model_checkpoint(dir.file("none.pt")); }).find("does not exist"),
            std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
