#include "fingertrack/learn/train_run.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "fingertrack/core/files.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

const std::string& dataset_dir() {
  static TempDir* dir = new TempDir();
  static const std::string path = testing::write_small_dataset(dir->path());
  return path;
}

TrainRequest request(const std::string& out) {
  TrainRequest r;
  r.dataset = dataset_dir();
  r.out = out;
  r.options = testing::tiny_options();
  r.options.trainer.max_epochs = 3;
  return r;
}

TEST(TrainRun, TrainsBothModelsIntoOneRunDirectory) {
  TempDir tmp;
  const std::string out = tmp.file("run");
  const TrainRunSummary s = run_training(request(out));
  ASSERT_EQ(s.models.size(), 2u);
  EXPECT_EQ(s.models[0].kind, ModelRole::kMarker);
  EXPECT_EQ(s.models[1].kind, ModelRole::kJoint);
  for (const char* f : {"config.toml", "run.toml", "hand_model.toml", "dataset_manifest.toml",
                        "summary.toml", "marker/best.pt", "marker/last.pt", "marker/log.csv",
                        "joint/best.pt", "joint/log.csv"})
    EXPECT_TRUE(core::path_exists(out + "/" + f)) << f;
  // The resolved config is the one that was used.
  EXPECT_EQ(core::read_text_file(out + "/config.toml"), to_toml(request(out).options));
  EXPECT_EQ(core::read_text_file(out + "/hand_model.toml"), testing::reference_hand().config_text());
  const RunResult r = read_run_summary(out);
  ASSERT_EQ(r.models.size(), 2u);
  EXPECT_EQ(r.models[1].epochs, 3);
  EXPECT_EQ(r.models[1].figures.unit, "deg");
  EXPECT_NEAR(r.models[1].figures.rmse, s.models[1].figures.rmse, 1e-9);
  EXPECT_NEAR(r.models[0].best_val_loss, s.models[0].best_val_loss, 1e-12);
  const std::string report = s.report();
  EXPECT_NE(report.find("occluded markers"), std::string::npos) << report;
  EXPECT_NE(report.find(" cm, MAE "), std::string::npos) << report;
  EXPECT_NE(report.find(" deg, MAE "), std::string::npos) << report;
}

TEST(TrainRun, SingleModelAndRefusedOutput) {
  TempDir tmp;
  TrainRequest r = request(tmp.file("joint_only"));
  r.models = "joint";
  const TrainRunSummary s = run_training(r);
  ASSERT_EQ(s.models.size(), 1u);
  EXPECT_FALSE(core::path_exists(tmp.file("joint_only/marker")));
  // The directory now holds files: refused without force.
  EXPECT_NE(error_of([&] { run_training(r); }).find("--force"), std::string::npos);
  r.models = "hand";
  r.out = tmp.file("other");
  EXPECT_NE(error_of([&] { run_training(r); }).find("marker, joint or both"), std::string::npos);
}

TEST(TrainRun, SettingsTheDatasetRefutesLeaveNoRunDirectory) {
  TempDir tmp;
  TrainRequest r = request(tmp.file("run"));
  r.options.marker.occlusion.min_visible = 100;
  EXPECT_NE(error_of([&] { run_training(r); }).find("min_visible = 100"), std::string::npos);
  r.options = request("").options;
  r.options.marker.occlusion.protected_markers = {"NOPE"};
  EXPECT_NE(error_of([&] { run_training(r); }).find("NOPE"), std::string::npos);
  EXPECT_FALSE(core::path_exists(tmp.file("run")));
}

// A gru window longer than every val piece is refused when the sequences are cut, after the
// run folder was made: the folder goes again (nothing to resume), an existing one stays.
TEST(TrainRun, ARunRefusedBeforeItsFirstCheckpointLeavesNoFolder) {
  TempDir tmp;
  TrainRequest r = request(tmp.file("new/run"));
  r.models = "marker";
  r.options.marker.kind = runtime::NetKind::kGru;
  r.options.marker.hidden = {8};
  r.options.marker.dropout = {0.0};
  r.options.marker.sequence.length = 100000;
  r.options.marker.sequence.burn_in = 4;
  const std::string msg = testing::error_of([&] { run_training(r); });
  EXPECT_NE(msg.find("has no run of at least length = 100000 frames"), std::string::npos) << msg;
  EXPECT_FALSE(core::path_exists(r.out));
  std::filesystem::create_directories(tmp.file("kept"));
  core::write_text_file_atomic(tmp.file("kept/notes.txt"), "mine");
  r.out = tmp.file("kept");
  r.force = true;
  EXPECT_THROW(run_training(r), core::InputError);
  EXPECT_TRUE(core::path_exists(tmp.file("kept/notes.txt")));
}

TEST(TrainRun, ResumeContinuesTheInterruptedModelThenTheNext) {
  TempDir tmp;
  const std::string out = tmp.file("run");
  TrainHooks stop;
  stop.after_epoch = [](const EpochRecord& e) { return e.epoch < 2; };
  const TrainRunSummary first = run_training(request(out), stop);
  ASSERT_EQ(first.models.size(), 1u);  // the joint predictor waits for the resume
  EXPECT_FALSE(first.models[0].finished);
  TrainRequest resume;
  resume.resume = out;
  resume.resume_overrides = {"threads=1", "trainer.max_epochs=4"};
  const TrainRunSummary second = run_training(resume);
  ASSERT_EQ(second.models.size(), 2u);
  EXPECT_EQ(second.models[0].start_epoch, 2);
  EXPECT_EQ(second.models[0].epochs, 4);
  EXPECT_EQ(second.models[1].epochs, 4);
  EXPECT_NE(core::read_text_file(out + "/config.toml").find("max_epochs = 4"), std::string::npos);
  // Overrides that would change the result are refused.
  resume.resume_overrides = {"trainer.lr=0.1"};
  EXPECT_NE(error_of([&] { run_training(resume); }).find("only threads"), std::string::npos);
  TrainRequest not_a_run;
  not_a_run.resume = tmp.path();
  EXPECT_NE(error_of([&] { run_training(not_a_run); }).find("run.toml"), std::string::npos);
}

TEST(TrainRun, TrainingCurveFigureIsWritten) {
  TempDir tmp;
  TrainRequest r = request(tmp.file("run"));
  r.models = "joint";
  r.options.output.plot = true;
  run_training(r);
  const std::string png = core::read_text_file(tmp.file("run/joint/curve.png"));
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(TrainRun, ModelSelection) {
  EXPECT_EQ(parse_model_selection("both", "x").size(), 2u);
  EXPECT_EQ(parse_model_selection("marker", "x").front(), ModelRole::kMarker);
  EXPECT_NE(error_of([] { parse_model_selection("all", "--model"); }).find("--model"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
