// track_replay: reading what `track` replays (marker files with the import options, the
// mapping, missing names) and the BVH skeleton of the hand model.
#include "fingertrack/replay/track_replay.h"

#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/runtime/reference_model.h"
#include "test_support.h"

namespace fingertrack::replay {
namespace {

TEST(TrackReplay, ReadsMarkerFilesWithTheImportOptions) {
  fingertrack::testing::TempDir dir;
  // Model order B, A; the file has A, B, an extra column and no time: rate from the options.
  core::write_text_file_atomic(dir.file("r.csv"),
                         "Frame,A-X,A-Y,A-Z,B-X,B-Y,B-Z,note\n1,1,2,3,4,5,6,x\n2,1,2,3,nan,nan,nan,y\n");
  io::MarkerFileOptions o;
  EXPECT_THROW(read_track_input(dir.file("r.csv"), {"B", "A"}, "", o), core::InputError);  // 'note'
  o.ignore_unknown_columns = true;
  EXPECT_THROW(read_track_input(dir.file("r.csv"), {"B", "A"}, "", o), core::InputError);  // no rate
  o.rate_hz = 50;
  o.units = "mm";
  const TrackInput in = read_track_input(dir.file("r.csv"), {"B", "A"}, "", o);
  EXPECT_EQ(in.T, 2);
  EXPECT_EQ(in.M, 2);
  EXPECT_EQ(in.fps, 50.0);
  EXPECT_NEAR(in.p[0], 0.004, 1e-7);  // B first
  EXPECT_EQ(in.vis, (std::vector<uint8_t>{1, 1, 0, 1}));
  EXPECT_EQ(in.source, dir.file("r.csv"));
  // A model marker the file lacks: named, with the way out.
  try {
    read_track_input(dir.file("r.csv"), {"B", "C"}, "", o);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lacks markers the model tracks: C (rename them with a mapping file: --map"),
              std::string::npos)
        << e.what();
  }
  core::write_text_file_atomic(dir.file("map.toml"), "[markers]\nA = \"C\"\nB = \"B\"\n");
  const TrackInput mapped = read_track_input(dir.file("r.csv"), {"B", "C"}, dir.file("map.toml"), o);
  EXPECT_NEAR(mapped.p[3], 0.001, 1e-7);  // C <- A
}

TEST(TrackReplay, BvhSkeletonFollowsTheRootPose) {
  const hand::HandModel hand = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  TrackInput in;
  in.T = 2;
  in.fps = 100;
  TrackOutput out;
  const int nb = hand.num_bones();
  for (int64_t t = 0; t < in.T; ++t) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(0.1 * double(t), 1.0, 0.0);
    out.X_WH.resize(size_t(in.T) * 7);
    core::pose_to_array7(X, &out.X_WH[size_t(t) * 7]);
    for (int b = 0; b < nb; ++b) out.R_PB.insert(out.R_PB.end(), {1.0, 0.0, 0.0, 0.0});
  }
  const io::GloveRecording g = bvh_animation(hand, in, out);
  io::validate_glove_recording(g, "bvh");
  EXPECT_EQ(g.num_frames(), 2);
  EXPECT_NEAR(g.frame_time_s, 0.01, 1e-12);
  EXPECT_EQ(g.joints[0].name, hand.bones()[0].name);
  EXPECT_TRUE(g.joints[0].has_position_channels());
  EXPECT_NEAR(g.translation(1, 0).x(), 0.1, 1e-6);  // X_WH is stored as float
  // Fingertip end sites are End Sites, not joints.
  EXPECT_EQ(g.joint_index("index_tip"), -1);
  EXPECT_LT(g.num_joints(), nb);
}

// The reference model with its hand model replays the hand model's own markers (a slowly
// bending hand); `far_marker` >= 0 is moved 0.3 m off in every frame.
struct ReplayedHand {
  runtime::Tracker tr;
  TrackInput in;
  TrackOutput out;
  std::string report;

  explicit ReplayedHand(int far_marker)
      : tr(runtime::load_reference_model(fingertrack::testing::shared_data("pavllo2018"),
                                         core::read_text_file(fingertrack::testing::config_path("hand/pavllo2018.toml")),
                                         fingertrack::testing::config_path("hand/pavllo2018.toml"))) {
    const hand::HandModel& hand = *tr.hand_model();
    hand::HandData data = hand.make_data();
    in.T = 20;
    in.M = hand.num_markers();
    in.fps = 100;
    Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
    X_WH.translation() = Eigen::Vector3d(0.1, 1.2, 0.3);
    for (int64_t t = 0; t < in.T; ++t) {
      std::vector<double> q(size_t(hand.num_dofs()), 0.0);
      for (int d = 0; d < hand.num_dofs(); ++d)
        q[size_t(d)] = std::clamp(0.01 * double(t), hand.dofs()[d].lower, hand.dofs()[d].upper);
      hand.forward_kinematics(X_WH, q.data(), &data);
      in.time.push_back(double(t) / in.fps);
      for (int m = 0; m < in.M; ++m) {
        const int hm = hand.marker_index(tr.bundle().marker_names[size_t(m)]);
        for (int k = 0; k < 3; ++k)
          in.p.push_back(float(data.p_WM(k, hm)) + (m == far_marker && k == 1 ? 0.3f : 0.0f));
        in.vis.push_back(1);
      }
    }
    out = replay(tr, in, false);
    report = replay_report(tr, in, out);
  }
};

TEST(TrackReplay, ReportCountsTheVisibleMarkersRejectedAsOutliers) {
  const ReplayedHand clean(-1);
  EXPECT_EQ(clean.out.outlier_samples, 0);
  EXPECT_NE(clean.report.find("visible markers rejected as outliers: 0.00 per frame\n"), std::string::npos)
      << clean.report;
  // A fingertip (LMIF) out of the hand's reach in every frame: rejected each time, named,
  // with what that usually means.
  const ReplayedHand far(5);
  ASSERT_EQ(far.tr.bundle().marker_names[5], "LMIF");
  EXPECT_EQ(far.out.outlier_samples, far.in.T);
  EXPECT_EQ(far.out.outliers_per_marker[5], far.in.T);
  EXPECT_EQ(far.out.visible_per_marker[5], far.in.T);
  EXPECT_NE(far.report.find("visible markers rejected as outliers: 1.00 per frame; most: LMIF 100 % of the frames each"),
            std::string::npos)
      << far.report;
  EXPECT_NE(far.report.find("fingertrack model fit"), std::string::npos) << far.report;
  EXPECT_EQ(clean.report.find("model fit"), std::string::npos) << clean.report;
}

}  // namespace
}  // namespace fingertrack::replay
