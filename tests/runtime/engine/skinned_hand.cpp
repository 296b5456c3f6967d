// A skinned hand driven through the C API only, as a game engine would: the skeleton queried
// from the tracker (bone chain, rest offsets and rotations), every frame the wrist pose and the
// local bone rotations composed down the chain. Checked against
//  - the model file's hand model (the bone chain and rest pose are its bones),
//  - `fingertrack track --h5` on the same frames (`track --csv` wrote them): the angles, the
//    wrist pose, and the bone poses from the hand model's forward kinematics of those angles,
//  - the same hand composed in Unity's and Unreal's frames from converted offsets and
//    rotations (ft_*_to_engine): the converted world positions of the bones.
//   test_runtime_skinned_hand MODEL.pt MARKERS.csv PRED.h5
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "fingertrack/runtime/fingertrack.h"
#include "fingertrack/runtime/model_bundle.h"

namespace {

int g_failures = 0;
#define CHECK(cond, ...)                                                       \
  do {                                                                         \
    if (!(cond)) {                                                             \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                       \
      std::fputc('\n', stderr);                                                \
      if (++g_failures > 20) std::exit(1);                                     \
    }                                                                          \
  } while (0)

struct Pose {
  Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
};
Eigen::Quaternionf quat(const float* wxyz) { return Eigen::Quaternionf(wxyz[0], wxyz[1], wxyz[2], wxyz[3]); }

// X_WB = X_WP * [R_PB | offset]: what an engine's transform hierarchy computes.
std::vector<Pose> compose(const std::vector<int>& parents, const std::vector<float>& offsets,
                          const std::vector<float>& rotations, const float* root7) {
  std::vector<Pose> X(parents.size());
  X[0].p = Eigen::Vector3f(root7[0], root7[1], root7[2]);
  X[0].q = quat(root7 + 3);
  for (size_t b = 1; b < parents.size(); ++b) {
    const Pose& P = X[size_t(parents[b])];
    X[b].p = P.p + P.q * Eigen::Vector3f(offsets[3 * b], offsets[3 * b + 1], offsets[3 * b + 2]);
    X[b].q = P.q * quat(&rotations[4 * b]);
  }
  return X;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace fingertrack;
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL.pt MARKERS.csv PRED.h5\n", argv[0]);
    return 2;
  }
  try {
    ft_tracker* tr = nullptr;
    if (ft_tracker_create(argv[1], nullptr, &tr) != FT_OK) {
      std::fprintf(stderr, "%s\n", ft_last_error_message(nullptr));
      return 1;
    }
    const int M = ft_tracker_num_markers(tr), J = ft_tracker_num_joints(tr), B = ft_tracker_num_bones(tr);
    std::vector<int> parents(B);
    std::vector<float> offsets(3 * B), rest(4 * B);
    CHECK(ft_tracker_get_skeleton(tr, parents.data(), offsets.data(), rest.data(), B) == FT_OK, "skeleton");

    // The bone chain is the model's hand model.
    const runtime::ModelBundle bundle = runtime::load_model_file(argv[1]);
    const hand::HandModel hand = hand::HandModel::parse(bundle.hand_model, "model file hand_model.toml");
    CHECK(hand.num_bones() == B, "%d bones, the hand model has %d", B, hand.num_bones());
    for (int b = 0; b < B && b < hand.num_bones(); ++b) {
      const hand::BoneSpec& bs = hand.bones()[size_t(b)];
      CHECK(bs.name == ft_tracker_bone_name(tr, b), "bone %d name", b);
      CHECK(bs.parent == parents[size_t(b)], "bone %d parent", b);
      CHECK((bs.offset_P.cast<float>() - Eigen::Vector3f(&offsets[3 * b])).norm() < 1e-7f, "bone %d offset", b);
      CHECK(bs.R_PB_rest.cast<float>().angularDistance(quat(&rest[4 * b])) < 1e-6f, "bone %d rest rotation", b);
    }
    CHECK((ft_tracker_hand_side(tr) == FT_HAND_LEFT) == (hand.hand_side() == "left"), "hand side");

    const io::MarkerRecording rec = io::read_marker_csv(argv[2]);
    const io::Session pred = io::read_session(argv[3]);
    CHECK(rec.num_frames() == pred.num_frames && rec.num_frames() > 0, "frames %lld vs %lld",
          (long long)rec.num_frames(), (long long)pred.num_frames);
    CHECK(pred.joint_names == bundle.joint_names, "joint order");
    std::vector<int> col(M, -1);
    for (int m = 0; m < M; ++m) col[size_t(m)] = rec.marker_index(ft_tracker_marker_name(tr, m));
    std::vector<int> dof(J);
    for (int j = 0; j < J; ++j) dof[size_t(j)] = hand.dof_index(bundle.joint_names[size_t(j)]);

    std::vector<float> p(3 * M), angles(J), R(4 * B);
    std::vector<uint8_t> vis(M);
    hand::HandData fk = hand.make_data();
    std::vector<double> q_model(hand.num_dofs(), 0.0);
    int compared = 0, hidden_frames = 0;
    double worst_angle = 0, worst_bone_m = 0, worst_engine = 0;
    for (int64_t t = 0; t < rec.num_frames(); ++t) {
      int n_vis = 0;
      for (int m = 0; m < M; ++m) {
        vis[m] = rec.is_visible(t, col[m]) ? 1 : 0;
        n_vis += vis[m];
        const Eigen::Vector3f x = rec.position(t, col[m]);
        for (int k = 0; k < 3; ++k) p[3 * m + k] = x[k];
      }
      hidden_frames += n_vis < M;
      CHECK(ft_tracker_update(tr, rec.time[size_t(t)], p.data(), vis.data(), M) == FT_OK, "frame %lld: %s",
            (long long)t, ft_last_error_message(tr));
      if (ft_tracker_state(tr) == FT_STATE_NO_POSE) continue;
      float root[7];
      ft_tracker_get_wrist_pose(tr, root);
      ft_tracker_get_angles(tr, angles.data(), J);
      ft_tracker_get_bone_rotations(tr, R.data(), B);
      const float* a_ref = &pred.pred_angles[size_t(t) * J];
      const float* x_ref = &pred.pred_X_WH[size_t(t) * 7];
      for (int j = 0; j < J; ++j) worst_angle = std::max(worst_angle, double(std::abs(angles[j] - a_ref[j])));
      for (int k = 0; k < 7; ++k) CHECK(std::abs(root[k] - x_ref[k]) < 1e-6f, "frame %lld wrist pose", (long long)t);
      // The engine's hierarchy from the queried skeleton vs the hand model's kinematics of
      // `track --h5`'s angles and wrist pose.
      const std::vector<Pose> X = compose(parents, offsets, R, root);
      Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
      X_WH.translation() = Eigen::Vector3d(x_ref[0], x_ref[1], x_ref[2]);
      X_WH.linear() = Eigen::Quaterniond(x_ref[3], x_ref[4], x_ref[5], x_ref[6]).normalized().toRotationMatrix();
      for (int j = 0; j < J; ++j) q_model[size_t(dof[size_t(j)])] = a_ref[j];
      hand.forward_kinematics(X_WH, q_model.data(), &fk);
      for (int b = 0; b < B; ++b) {
        worst_bone_m = std::max(worst_bone_m, (X[b].p.cast<double>() - fk.X_WB[b].translation()).norm());
        const Eigen::Quaterniond q_ref(fk.X_WB[b].linear());
        CHECK(X[b].q.cast<double>().angularDistance(q_ref) < 1e-4, "frame %lld bone %d rotation", (long long)t, b);
      }
      // The same hand in Unity's and Unreal's frames: converted pieces, composed there, land on
      // the converted world positions.
      for (ft_engine e : {FT_ENGINE_UNITY, FT_ENGINE_UNREAL}) {
        std::vector<float> eo(3 * B), er(4 * B);
        float eroot[7];
        ft_pose_to_engine(e, FT_AXIS_Z, root, eroot);
        for (int b = 0; b < B; ++b) {
          ft_position_to_engine(e, FT_AXIS_Z, &offsets[3 * b], &eo[3 * b]);
          ft_rotation_to_engine(e, FT_AXIS_Z, &R[4 * b], &er[4 * b]);
        }
        const std::vector<Pose> XE = compose(parents, eo, er, eroot);
        const float scale = e == FT_ENGINE_UNREAL ? 100.0f : 1.0f;
        for (int b = 0; b < B; ++b) {
          float w[3];
          ft_position_to_engine(e, FT_AXIS_Z, X[b].p.data(), w);
          worst_engine = std::max(worst_engine, double((XE[b].p - Eigen::Vector3f(w)).norm() / scale));
        }
      }
      ++compared;
    }
    CHECK(compared > rec.num_frames() / 2, "%d frames compared", compared);
    CHECK(hidden_frames > 0, "the session hides no marker");
    CHECK(worst_angle <= 1e-5, "angles differ from track --h5 by %g rad", worst_angle);
    CHECK(worst_bone_m < 1e-5, "bone positions differ from the hand model's kinematics by %g m", worst_bone_m);
    CHECK(worst_engine < 1e-5, "the engine-frame hierarchy differs by %g m", worst_engine);
    std::printf("skinned hand: %d bones, %d frames (%d with hidden markers): angles within %.2g rad of "
                "track --h5, bones within %.2g m of the hand model, engine frames within %.2g m\n",
                B, compared, hidden_frames, worst_angle, worst_bone_m, worst_engine);
    ft_tracker_destroy(tr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  if (g_failures) {
    std::fprintf(stderr, "%d check(s) failed\n", g_failures);
    return 1;
  }
  return 0;
}
