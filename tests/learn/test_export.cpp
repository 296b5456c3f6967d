#include "fingertrack/learn/export.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "fingertrack/core/files.h"
#include "fingertrack/learn/train_run.h"
#include "fingertrack/runtime/script_model.h"
#include "fingertrack/learn/trainer.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

TEST(Export, BundleFromARunHoldsBothNetworksAndTheMetadata) {
  TempDir tmp;
  const std::string manifest = testing::write_small_dataset(tmp.file(""));
  TrainRequest r;
  r.dataset = manifest;
  r.out = tmp.file("run");
  r.options = testing::tiny_options();
  r.options.trainer.max_epochs = 2;
  run_training(r);
  const runtime::ModelBundle b = bundle_from_run(r.out);
  EXPECT_NO_THROW(b.validate("bundle"));
  // load_model_path (what the CLI gives eval): a run folder is bundle_from_run.
  EXPECT_EQ(load_model_path(r.out).joint_net.describe(), b.joint_net.describe());
  EXPECT_NE(error_of([&] { load_model_path(tmp.file("gone")); }).find("no such model file or run directory"),
            std::string::npos);
  const hand::HandModel& model = testing::reference_hand();
  EXPECT_EQ(b.marker_names, model.marker_names());
  EXPECT_EQ(b.joint_names, model.joint_names());
  EXPECT_EQ(b.alignment_markers, model.alignment_markers());
  EXPECT_EQ(b.hand, model.hand_side());
  EXPECT_LT((b.template_H - model.rest_markers_H().cast<float>()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(std::get<runtime::Mlp>(b.marker_net).describe(), "27-16-27");
  EXPECT_EQ(b.joint_net.describe(), "27-16-16-26");
  EXPECT_EQ(b.marker_norm.input_std.size(), 27);
  EXPECT_EQ(b.joint_norm.output_mean.size(), 26);
  EXPECT_EQ(b.hand_model, model.config_text());
  EXPECT_EQ(b.train_config, core::read_text_file(r.out + "/config.toml"));
  EXPECT_NE(b.dataset.find("synthetic"), std::string::npos);
  // The bundle's networks are the best checkpoints.
  const ModelCheckpoint c = read_model_checkpoint(r.out + "/joint/best.pt");
  Eigen::VectorXf x(27);
  for (int i = 0; i < 27; ++i) x[i] = 0.01f * float(i % 7) - 0.03f;
  EXPECT_TRUE(runtime::mlp_forward(b.joint_net, b.joint_norm, x).isApprox(runtime::mlp_forward(std::get<runtime::Mlp>(c.net), c.norm, x)));
  // And the runtime can write and read it back.
  runtime::save_model_file(tmp.file("model.pt"), b);
  const runtime::ModelBundle back = runtime::load_model_file(tmp.file("model.pt"));
  EXPECT_TRUE(runtime::mlp_forward(back.joint_net, back.joint_norm, x).isApprox(runtime::mlp_forward(b.joint_net, b.joint_norm, x)));
  // A file path is load_model_file.
  EXPECT_TRUE(runtime::mlp_forward(load_model_path(tmp.file("model.pt")).joint_net, back.joint_norm, x)
                  .isApprox(runtime::mlp_forward(back.joint_net, back.joint_norm, x)));
}

// A run with a tcn marker net exports its checkpoint's weights, and the model file's
// TorchScript methods agree with them (check_model_file runs them).
TEST(Export, TcnRunExportsTheCheckpointsNet) {
  TempDir tmp;
  const std::string manifest = testing::write_small_dataset(tmp.file(""));
  TrainRequest r;
  r.dataset = manifest;
  r.out = tmp.file("run");
  r.models = "marker";
  r.options = testing::tiny_options();
  r.options.marker.kind = runtime::NetKind::kTcn;
  r.options.marker.hidden = {8, 8};
  r.options.marker.dropout = {0.0, 0.0};
  r.options.marker.sequence.length = 16;
  r.options.marker.sequence.burn_in = 4;
  r.options.marker.sequence.windows_per_epoch = 32;
  r.options.marker.sequence.val_windows = 8;
  r.options.trainer.batch_size = 16;
  r.options.trainer.max_epochs = 1;
  run_training(r);
  const runtime::ModelBundle b = bundle_from_run(r.out);
  EXPECT_EQ(b.marker_kind(), runtime::NetKind::kTcn);
  EXPECT_EQ(b.describe_marker_net(), "tcn(45: 8x2 k2 d1-2)-27");
  const ModelCheckpoint c = read_model_checkpoint(r.out + "/marker/best.pt");
  ASSERT_EQ(std::get<runtime::TcnNet>(c.net).layers.size(), 2u);
  EXPECT_EQ(std::get<runtime::TcnNet>(b.marker_net).layers[1].W, std::get<runtime::TcnNet>(c.net).layers[1].W);
  EXPECT_EQ(std::get<runtime::TcnNet>(b.marker_net).head.layers[0].W, std::get<runtime::TcnNet>(c.net).head.layers[0].W);
  runtime::save_model_file(tmp.file("model.pt"), b);
  const runtime::ModelBundle back = runtime::check_model_file(tmp.file("model.pt"));
  EXPECT_EQ(back.marker_state_size(), 45 + 2 * 8);
  EXPECT_EQ(std::get<runtime::TcnNet>(back.marker_net).layers[0].W, std::get<runtime::TcnNet>(b.marker_net).layers[0].W);
}

// A marker-only run exports (test_marker_only.cpp); a run that has not finished a model it
// trains does not.
TEST(Export, RunWithAnUnfinishedModelIsRefused) {
  TempDir tmp;
  const std::string manifest = testing::write_small_dataset(tmp.file(""));
  TrainRequest r;
  r.dataset = manifest;
  r.out = tmp.file("run");
  r.models = "marker";
  r.options = testing::tiny_options();
  r.options.trainer.max_epochs = 1;
  run_training(r);
  EXPECT_FALSE(bundle_from_run(r.out).has_joints());
  // Finished: nothing to say. Interrupted (a hook's stop, or killed before summary.toml):
  // it exports, and export / evaluate say what its model lacks.
  EXPECT_EQ(unfinished_run_note(r.out), "");
  std::string summary = core::read_text_file(r.out + "/summary.toml");
  ASSERT_NE(summary.find("finished = true"), std::string::npos) << summary;
  summary.replace(summary.find("finished = true"), 15, "finished = false");
  core::write_text_file_atomic(r.out + "/summary.toml", summary);
  std::string note = unfinished_run_note(r.out);
  EXPECT_NE(note.find(r.out + " has not finished training (its marker predictor stopped at epoch 1)"), std::string::npos)
      << note;
  EXPECT_NE(note.find("without the classical blend"), std::string::npos) << note;
  EXPECT_NE(note.find("--resume " + r.out), std::string::npos) << note;
  std::filesystem::remove(r.out + "/summary.toml");
  note = unfinished_run_note(r.out);
  EXPECT_NE(note.find("(no summary.toml: stopped during its first model)"), std::string::npos) << note;
  EXPECT_FALSE(bundle_from_run(r.out).has_joints());
  std::filesystem::remove(r.out + "/marker/best.pt");
  const std::string msg = error_of([&] { bundle_from_run(r.out); });
  EXPECT_NE(msg.find("no trained marker predictor"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { bundle_from_run(tmp.path()); }).find("not a training run"),
            std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
