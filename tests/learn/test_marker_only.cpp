// Marker-only datasets (data.targets = "none"): sessions without /fused or /truth train the
// marker predictor on their complete marker frames, and the run exports a model file
// without a joint net that the runtime tracks with.
#include <gtest/gtest.h>

#include "fingertrack/core/files.h"
#include "fingertrack/io/session.h"
#include "fingertrack/learn/dataset.h"
#include "fingertrack/learn/export.h"
#include "fingertrack/learn/train_run.h"
#include "fingertrack/runtime/tracker.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

// Markers only: no /truth, no /fused (a recording nobody fused).
std::string write_marker_only_dataset(const std::string& dir) {
  testing::SynthOptions o;
  o.frames = 200;
  o.fused = false;
  o.truth = false;
  return testing::write_synth_dataset(dir, {{"S1", "train", o}, {"S2", "train", o},
                                            {"S3", "val", o}, {"S4", "test", o}});
}

DataOptions no_targets() {
  DataOptions d;
  d.targets = TargetSource::kNone;
  return d;
}

TEST(MarkerOnly, DatasetKeepsEveryCompleteMarkerFrameAndNoAngles) {
  TempDir tmp;
  const std::string manifest = write_marker_only_dataset(tmp.path());
  const TrainingSet ds = load_training_set(manifest, no_targets());
  EXPECT_FALSE(ds.has_angles());
  EXPECT_GT(ds.train.frames, 0);
  EXPECT_TRUE(ds.train.angles.empty());
  EXPECT_EQ(ds.num_joints(), testing::reference_hand().num_dofs());  // the layout's names
  for (const SessionUsage& u : ds.sessions) {
    if (u.split == "test") continue;
    EXPECT_EQ(u.used + u.occluded + u.bad_alignment, u.frames) << u.name;
    EXPECT_EQ(u.invalid + u.bad_target, 0) << u.name;
  }
  // The default targets need /fused: the error names the marker-only way out.
  const std::string e = error_of([&] { load_training_set(manifest, DataOptions()); });
  EXPECT_NE(e.find("data.targets = \"none\""), std::string::npos) << e;
  // On a fused dataset, "none" also ignores /fused/valid: more frames than "fused" keeps.
  TempDir fused_dir;
  const std::string fused = testing::write_small_dataset(fused_dir.path(), 200);
  EXPECT_GT(load_training_set(fused, no_targets()).train.frames,
            load_training_set(fused, DataOptions()).train.frames);
}

TEST(MarkerOnly, TrainsTheMarkerPredictorExportsAndTracks) {
  TempDir tmp;
  TrainRequest r;
  r.dataset = write_marker_only_dataset(tmp.file(""));
  r.out = tmp.file("run");
  r.models = "marker";
  r.options = testing::tiny_options();
  r.options.data.targets = TargetSource::kNone;
  r.options.trainer.max_epochs = 2;
  const TrainRunSummary s = run_training(r);
  ASSERT_EQ(s.models.size(), 1u);
  EXPECT_EQ(s.models[0].figures.unit, "cm");
  EXPECT_GT(s.models[0].figures.count, 0);

  const runtime::ModelBundle b = bundle_from_run(r.out);
  EXPECT_FALSE(b.has_joints());
  EXPECT_TRUE(b.joint_names.empty());
  EXPECT_EQ(b.marker_names, testing::reference_hand().marker_names());
  runtime::save_model_file(tmp.file("markers.pt"), b);
  runtime::Tracker tr(tmp.file("markers.pt"));
  EXPECT_EQ(tr.num_joints(), 0);
  const io::Session test = io::read_session(tmp.file("S4_4.h5"));
  const int M = test.num_markers();
  std::vector<uint8_t> vis(test.markers_visible.begin(), test.markers_visible.begin() + M);
  vis[3] = 0;  // hide one marker: filled by the network
  const runtime::TrackerFrame& f = tr.update(0.0, test.markers_p_W.data(), vis.data(), M);
  EXPECT_EQ(f.status, runtime::TrackStatus::kTracked);
  EXPECT_TRUE(f.angles.empty());
  EXPECT_EQ(f.predicted[3], 1);
  for (float v : f.p_W) EXPECT_TRUE(std::isfinite(v));

  // The joint predictor cannot train without angles: refused before anything is written.
  r.models = "both";
  r.out = tmp.file("both");
  const std::string e = error_of([&] { run_training(r); });
  EXPECT_NE(e.find("--model marker"), std::string::npos) << e;
  EXPECT_FALSE(core::path_exists(r.out));
}

TEST(MarkerOnly, ARunWithoutAMarkerPredictorDoesNotExport) {
  TempDir tmp;
  TrainRequest r;
  r.dataset = testing::write_small_dataset(tmp.file(""), 200);
  r.out = tmp.file("run");
  r.models = "joint";
  r.options = testing::tiny_options();
  r.options.trainer.max_epochs = 1;
  run_training(r);
  EXPECT_NE(error_of([&] { bundle_from_run(r.out); }).find("no marker predictor"),
            std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
