// `fingertrack track`: a recording replayed through the runtime into a BVH and a session file.
#include <gmock/gmock.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "kinematic_session.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;
using testing::TempDir;

class Track : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string hand_path = testing::config_path("hand/pavllo2018.toml");
    const auto r = run_cli("export --from-reference " + testing::shared_data("pavllo2018") +
                           " --hand-model " + hand_path + " --out " + model());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    // 1.5 s at 100 Hz of the hand model moving, the index tip (LMIF) hidden for 0.3 s and
    // all but two markers hidden for 5 frames.
    const hand::HandModel hand = hand::HandModel::load(hand_path);
    hand::HandData d = hand.make_data();
    rec_.names = hand.marker_names();
    rec_.rate_hz = 100.0;
    rec_.resize(150);
    truth_X_.resize(150);
    std::vector<double> q(hand.num_dofs());
    for (int t = 0; t < 150; ++t) {
      for (int k = 0; k < hand.num_dofs(); ++k) q[k] = 0.2 + 0.15 * std::sin(0.05 * t + k);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = Eigen::AngleAxisd(0.01 * t, Eigen::Vector3d::UnitY()).toRotationMatrix();
      X.translation() = Eigen::Vector3d(0.001 * t, 1.0, 0.2);
      truth_X_[t] = X;
      hand.forward_kinematics(X, q.data(), &d);
      for (int m = 0; m < hand.num_markers(); ++m) {
        const bool hidden = (rec_.names[m] == "LMIF" && t >= 40 && t < 70) || (t >= 100 && t < 105 && m >= 2);
        if (hidden)
          rec_.set_missing(t, m);
        else
          rec_.set(t, m, d.p_WM.col(m).cast<float>());
      }
    }
    io::write_marker_csv(dir_.file("rec.csv"), rec_);
  }
  std::string model() const { return dir_.file("ref.pt"); }

  TempDir dir_;
  io::MarkerRecording rec_;
  std::vector<Eigen::Isometry3d> truth_X_;
};

TEST_F(Track, CsvToBvhAndSession) {
  const auto r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv") + " --out " +
                         dir_.file("anim.bvh") + " --h5 " + dir_.file("pred.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("150 frames: 145 tracked, 5 held, 0 before the first pose"));
  EXPECT_THAT(r.output, HasSubstr("tracker time per frame: median"));

  const io::GloveRecording bvh = io::read_bvh(dir_.file("anim.bvh"));
  ASSERT_EQ(bvh.num_frames(), 150);
  EXPECT_NEAR(bvh.frame_time_s, 0.01, 1e-9);
  EXPECT_EQ(bvh.joints[0].name, "hand");
  EXPECT_GE(bvh.joint_index("index3"), 0);
  EXPECT_GE(bvh.joint_index("thumb3"), 0);
  const io::Session s = io::read_session(dir_.file("pred.h5"));
  ASSERT_EQ(s.num_frames, 150);
  ASSERT_TRUE(s.has_pred());
  EXPECT_EQ(s.num_joints(), 26);
  EXPECT_EQ(s.marker_names, rec_.names);
  for (int t : {0, 50, 120}) {
    // Wrist pose: the BVH root, the session's /pred/X_WH and the truth agree.
    const Eigen::Isometry3d X = core::pose_from_array7(&s.pred_X_WH[size_t(t) * 7]);
    EXPECT_LT((X.translation() - truth_X_[t].translation()).norm(), 0.003) << t;
    EXPECT_LT((bvh.translation(t, 0) - X.translation()).norm(), 1e-5) << t;
    EXPECT_LT(core::rotation_angle_between(bvh.rotation(t, 0), Eigen::Quaterniond(X.linear())), 1e-4) << t;
    for (int j = 0; j < 26; ++j) EXPECT_TRUE(std::isfinite(s.pred_angles[size_t(t) * 26 + j]));
  }
  // The hidden index tip is filled (hidden in /markers/visible, flagged as predicted) and close
  // to where the truth was; observed markers are passed through.
  const int lmif = 5, M = 9;
  for (int t = 40; t < 70; ++t) {
    const size_t i = size_t(t) * M + lmif;
    EXPECT_EQ(s.pred_filled[i], 1) << t;
    EXPECT_EQ(s.markers_visible[i], 0) << t;
  }
  EXPECT_EQ(s.pred_filled[size_t(10) * M + lmif], 0);
  EXPECT_EQ(s.markers_p_W[(size_t(10) * M) * 3], rec_.p[(size_t(10) * M) * 3]);
}

// --csv writes the frames the tracker was fed (after --occlude) as a marker table in the
// model's order: tracking that table again gives the same predictions, bit for bit (what
// examples/track_session.c reads; tests/runtime/engine/skinned_hand.cpp drives the C API on it).
TEST_F(Track, CsvOutputIsTheTrackerInput) {
  auto r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv") +
                   " --occlude temporal-0-3s --seed 4 --csv " + dir_.file("fed.csv") + " --h5 " +
                   dir_.file("a.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + dir_.file("fed.csv")));
  const io::MarkerRecording fed = io::read_marker_csv(dir_.file("fed.csv"));
  EXPECT_EQ(fed.names, rec_.names);  // the model's order (the reference glove's)
  ASSERT_EQ(fed.num_frames(), rec_.num_frames());
  int64_t hidden_more = 0;
  for (size_t i = 0; i < fed.visible.size(); ++i) {
    EXPECT_LE(fed.visible[i], rec_.visible[i]) << i;  // the scenario only hides
    hidden_more += rec_.visible[i] - fed.visible[i];
    if (fed.visible[i]) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(fed.p[i * 3 + k], rec_.p[i * 3 + k]) << i;
    }
  }
  EXPECT_GT(hidden_more, 0);
  r = run_cli("track --model " + model() + " --in " + dir_.file("fed.csv") + " --h5 " + dir_.file("b.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Session a = io::read_session(dir_.file("a.h5")), b = io::read_session(dir_.file("b.h5"));
  ASSERT_EQ(a.pred_angles.size(), b.pred_angles.size());
  for (size_t i = 0; i < a.pred_angles.size(); ++i)
    ASSERT_TRUE(a.pred_angles[i] == b.pred_angles[i] || (std::isnan(a.pred_angles[i]) && std::isnan(b.pred_angles[i]))) << i;
  // Outputs are checked like the others: not over an input, not twice, not over a file.
  r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv") + " --csv " + dir_.file("rec.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("is an input of this command"));
  r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv") + " --csv " + dir_.file("fed.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("exists already"));
  r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv") + " --csv " + dir_.file("x.csv") +
              " --h5 " + dir_.file("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
}

// A marker-only model (train --model marker, data.targets = none) fills markers and
// predicts no angles: --h5 holds /pred without angles, and inspect reads it back.
TEST_F(Track, MarkerOnlyModelWritesPredWithoutAngles) {
  // Two complete-marker sessions of the same hand model (no truth, no fusion), trained small.
  std::filesystem::create_directories(dir_.file("data"));
  io::Manifest m;
  m.name = "markers";
  testing::KinematicSessionOptions ko;
  ko.truth = false;
  ko.source = io::SessionSource::kRecorded;
  for (const char* split : {"train", "val"}) {
    ko.subject = split == std::string("train") ? "S1" : "S2";
    ko.name = ko.subject + "_01";
    const double phase = ko.subject == "S1" ? 0.0 : 1.0;
    const io::Session s = testing::make_kinematic_session(
        testing::reference_hand(), ko,
        [&](double t, double* q) {
          for (int k = 0; k < testing::reference_hand().num_dofs(); ++k) q[k] = 0.2 + 0.15 * std::sin(3.0 * t + k + phase);
        },
        [](double t) {
          Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
          X.linear() = Eigen::AngleAxisd(0.6 * t, Eigen::Vector3d::UnitY()).toRotationMatrix();
          X.translation() = Eigen::Vector3d(0.06 * t, 1.0, 0.2);
          return X;
        },
        [](int64_t, int) { return false; });
    io::write_session(dir_.file("data/" + ko.name + ".h5"), s);
    io::ManifestEntry e;
    e.file = ko.name + ".h5";
    e.subject = ko.subject;
    e.split = split;
    m.sessions.push_back(e);
  }
  io::write_manifest(dir_.file("data/manifest.toml"), m);
  auto r = run_cli("-q train --dataset " + dir_.file("data") + " --model marker --set data.targets=none --config " +
                   testing::config_path("train/quick.toml") + " --set trainer.max_epochs=2 --threads 1 --out " +
                   dir_.file("run"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("-q export --run " + dir_.file("run") + " --out " + dir_.file("markers.pt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const std::string base = "track --model " + dir_.file("markers.pt") + " --in " + dir_.file("rec.csv");
  r = run_cli(base + " --out " + dir_.file("anim.bvh"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("is a marker-only model (no joint angles): cannot write a BVH"));
  r = run_cli(base + " --h5 " + dir_.file("pred.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("150 frames: "));
  const io::Session s = io::read_session(dir_.file("pred.h5"));
  ASSERT_TRUE(s.has_pred());
  EXPECT_EQ(s.num_joints(), 0);
  EXPECT_TRUE(s.pred_angles.empty());
  EXPECT_EQ(s.pred_X_WH.size(), size_t(150) * 7);
  // The hidden index tip is filled with a position, flagged, and left hidden in the mask.
  const int lmif = 5, M = 9;
  for (int t = 40; t < 70; ++t) {
    const size_t i = size_t(t) * M + lmif;
    EXPECT_EQ(s.pred_filled[i], 1) << t;
    EXPECT_EQ(s.markers_visible[i], 0) << t;
    EXPECT_TRUE(std::isfinite(s.markers_p_W[i * 3])) << t;
  }
  EXPECT_EQ(s.pred_filled[size_t(10) * M + lmif], 0);
  r = run_cli("inspect " + dir_.file("pred.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("groups           markers pred"));
  EXPECT_THAT(r.output, HasSubstr("joints           none"));
  EXPECT_THAT(r.output, HasSubstr("filled by the predictor; no angles (a marker-only model)"));
}

TEST_F(Track, OcclusionScenarioAndOptions) {
  const auto r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv") + " --h5 " +
                         dir_.file("occ.h5") + " --occlude per-frame-k2 --seed 3 --no-postprocess");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("finger corrections: 0.00 per frame"));
  const io::Session s = io::read_session(dir_.file("occ.h5"));
  int64_t filled = 0;
  for (uint8_t f : s.pred_filled) filled += f;
  EXPECT_GT(filled, 2 * 140);  // two extra hidden markers per frame
}

// --weight-precision half: the same session within 2e-3 rad per angle (the C API test's
// bound; the weights move by <= 2^-11 relative), not the same bits; a bad value names the flag.
TEST_F(Track, WeightPrecision) {
  const std::string base = "track --model " + model() + " --in " + dir_.file("rec.csv") +
                           " --occlude per-frame-k2 --seed 3 --h5 ";
  auto r = run_cli(base + dir_.file("float.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli(base + dir_.file("half.h5") + " --weight-precision half");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Session a = io::read_session(dir_.file("float.h5")), b = io::read_session(dir_.file("half.h5"));
  ASSERT_EQ(a.pred_angles.size(), b.pred_angles.size());
  ASSERT_FALSE(a.pred_angles.empty());
  float worst = 0.0f;
  for (size_t i = 0; i < a.pred_angles.size(); ++i)
    worst = std::max(worst, std::fabs(a.pred_angles[i] - b.pred_angles[i]));
  EXPECT_LT(worst, 2e-3f);
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
      __builtin_cpu_supports("f16c")) {
    EXPECT_NE(a.pred_angles, b.pred_angles);  // the half kernels ran
  }
#endif
  r = run_cli(base + dir_.file("x.h5") + " --weight-precision int8");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--weight-precision"));
  EXPECT_THAT(r.output, HasSubstr("\"half\""));
}

TEST_F(Track, TakesTheImportOptionsOfFuse) {
  // The same recording as a CSV in mm with 'Name-X' headers, a frame column, no time and an
  // extra column: --units, --marker-rate and --ignore-unknown-columns, as fuse takes them.
  std::string text = "Frame";
  for (const std::string& n : rec_.names) text += "," + n + "-X," + n + "-Y," + n + "-Z";
  text += ",quality\n";
  for (int t = 0; t < 150; ++t) {
    text += std::to_string(t);
    for (int m = 0; m < rec_.num_markers(); ++m)
      for (int k = 0; k < 3; ++k)
        text += rec_.is_visible(t, m) ? "," + std::to_string(1000.0 * rec_.position(t, m)[k]) : std::string(",nan");
    text += ",1\n";
  }
  core::write_text_file_atomic(dir_.file("mm.csv"), text);
  const std::string base = "track --model " + model() + " --in " + dir_.file("mm.csv") + " --h5 ";
  auto r = run_cli(base + dir_.file("a.h5") + " --units mm --marker-rate 100");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--ignore-unknown-columns"));
  r = run_cli(base + dir_.file("a.h5") + " --units mm --ignore-unknown-columns");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--marker-rate"));
  r = run_cli(base + dir_.file("a.h5") + " --units mm --marker-rate 100 --ignore-unknown-columns");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("150 frames: 145 tracked, 5 held"));
  const io::Session s = io::read_session(dir_.file("a.h5"));
  EXPECT_NEAR(s.fps, 100.0, 1e-9);
  EXPECT_NEAR(s.markers_p_W[0], rec_.p[0], 1e-6);
}

TEST_F(Track, BadInputIsAnError) {
  auto r = run_cli("track --model " + model() + " --in " + dir_.file("rec.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("nothing to write"));
  r = run_cli("track --model " + dir_.file("rec.csv") + " --in " + dir_.file("rec.csv") +
              " --out " + dir_.file("a.bvh"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("not a TorchScript model file"));
  io::MarkerRecording few = rec_;
  few.names[3] = "SOMETHING";
  io::write_marker_csv(dir_.file("few.csv"), few);
  r = run_cli("track --model " + model() + " --in " + dir_.file("few.csv") + " --out " +
              dir_.file("a.bvh"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("lacks markers the model tracks: LRIF"));
  EXPECT_FALSE(core::path_exists(dir_.file("a.bvh")));
}

TEST_F(Track, OutputsNeverReplaceInputsOrExistingFilesUnlessForced) {
  const std::string in = " --model " + model() + " --in " + dir_.file("rec.csv");
  const std::string before = core::read_text_file(dir_.file("rec.csv"));
  auto r = run_cli("track" + in + " --h5 " + dir_.file("rec.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("is an input of this command"));
  EXPECT_EQ(core::read_text_file(dir_.file("rec.csv")), before);
  r = run_cli("track" + in + " --out " + dir_.file("x.bvh") + " --h5 " + dir_.file("x.bvh"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("given as both --out and --h5"));
  core::write_text_file_atomic(dir_.file("keep.bvh"), "precious");
  r = run_cli("track" + in + " --out " + dir_.file("keep.bvh"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("exists already (use --force to replace it)"));
  EXPECT_EQ(core::read_text_file(dir_.file("keep.bvh")), "precious");
  r = run_cli("track" + in + " --out " + dir_.file("keep.bvh") + " --force");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(core::read_text_file(dir_.file("keep.bvh")), "precious");
}

}  // namespace
}  // namespace fingertrack
