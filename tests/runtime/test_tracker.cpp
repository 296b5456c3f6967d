// The Tracker end to end on the reference model: pose, hold behaviour, bad input, and no heap
// allocation per frame.
#include "fingertrack/runtime/tracker.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/hand/hand_model.h"
#include "runtime_test_util.h"

// Every heap allocation of the process goes through these while the counter is armed
// (operator new ends in malloc too; Eigen uses malloc directly). Not under AddressSanitizer,
// which owns malloc itself.
#if defined(__SANITIZE_ADDRESS__)
#define FT_COUNT_ALLOCS 0
#else
#define FT_COUNT_ALLOCS 1
#endif
#if FT_COUNT_ALLOCS
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
}
namespace {
std::atomic<bool> g_count_allocs{false};
std::atomic<long> g_allocs{0};
inline void note_alloc() {
  if (g_count_allocs.load(std::memory_order_relaxed)) g_allocs.fetch_add(1);
}
}  // namespace
extern "C" {
void* malloc(size_t n) {
  note_alloc();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note_alloc();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note_alloc();
  return __libc_realloc(p, n);
}
void* memalign(size_t al, size_t n) {
  note_alloc();
  return __libc_memalign(al, n);
}
void* aligned_alloc(size_t al, size_t n) {
  note_alloc();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, size_t al, size_t n) {
  note_alloc();
  *out = __libc_memalign(al, n);
  return *out ? 0 : ENOMEM;
}
}
#else
namespace {
std::atomic<bool> g_count_allocs{false};
std::atomic<long> g_allocs{0};
}  // namespace
#endif

namespace fingertrack::runtime {
namespace {

using testing::reference_dir;

ModelBundle reference_bundle() {
  const std::string path = testing::reference_hand_model_path();
  return load_reference_model(reference_dir(), core::read_text_file(path), path);
}

// Markers of the hand model at a pose: the input a perfect capture would give.
struct Capture {
  hand::HandModel hand;
  hand::HandData data;
  std::vector<double> q;
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  std::vector<float> p;
  std::vector<uint8_t> vis;

  explicit Capture(const std::string& hand_text)
      : hand(hand::HandModel::parse(hand_text, "test")), data(hand.make_data()), q(hand.num_dofs(), 0.0) {
    X_WH.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, 1, -0.3).normalized()).toRotationMatrix();
    X_WH.translation() = Eigen::Vector3d(0.1, 1.3, 0.4);
  }
  void pose(double phase) {
    for (int d = 0; d < hand.num_dofs(); ++d) {
      const hand::DofSpec& s = hand.dofs()[d];
      const double mid = 0.5 * (std::max(s.lower, -0.3) + std::min(s.upper, 0.8));
      q[d] = mid + 0.3 * std::sin(phase + d) * (std::min(s.upper, 0.8) - std::max(s.lower, -0.3));
    }
    hand.forward_kinematics(X_WH, q.data(), &data);
    const int M = hand.num_markers();
    p.resize(3 * M);
    vis.assign(M, 1);
    for (int m = 0; m < M; ++m)
      for (int k = 0; k < 3; ++k) p[3 * m + k] = float(data.p_WM(k, m));
  }
  void hide(int m) {
    vis[m] = 0;
    for (int k = 0; k < 3; ++k) p[3 * m + k] = std::numeric_limits<float>::quiet_NaN();
  }
};

void expect_finite(const TrackerFrame& f) {
  EXPECT_TRUE(f.X_WH.matrix().allFinite());
  for (float a : f.angles) EXPECT_TRUE(std::isfinite(a));
  for (float v : f.p_W) EXPECT_TRUE(std::isfinite(v));
  for (const auto& q : f.R_PB) EXPECT_TRUE(q.coeffs().allFinite());
}

TEST(Tracker, TracksTheReferenceModel) {
  const ModelBundle b = reference_bundle();
  Tracker tr(b);
  ASSERT_NE(tr.hand_model(), nullptr);
  EXPECT_EQ(tr.bone_names().size(), size_t(tr.hand_model()->num_bones()));
  Capture c(b.hand_model);
  c.pose(0.3);
  const TrackerFrame& f = tr.update(0.0, c.p.data(), c.vis.data(), 9);
  ASSERT_EQ(f.status, TrackStatus::kTracked);
  expect_finite(f);
  EXPECT_EQ(f.num_visible, 9);
  EXPECT_EQ(f.num_predicted, 0);
  // The alignment markers sit rigidly on the back of the hand: the wrist pose is exact.
  EXPECT_LT((f.X_WH.translation() - c.X_WH.translation()).norm(), 2e-3);
  EXPECT_LT(Eigen::AngleAxisd(f.X_WH.linear().transpose() * c.X_WH.linear()).angle(), 0.02);
  // Visible markers are passed through untouched.
  for (int i = 0; i < 27; ++i) EXPECT_EQ(f.p_W[i], c.p[i]);
  // Post-processing points the five fingers at their observed tips.
  EXPECT_EQ(f.fingers_corrected, 5);
  for (const auto& q : f.R_PB) EXPECT_NEAR(q.norm(), 1.0, 1e-9);

  // One fingertip hidden: predicted, not corrected.
  c.pose(0.35);
  c.hide(5);
  const TrackerFrame& g = tr.update(0.01, c.p.data(), c.vis.data(), 9);
  ASSERT_EQ(g.status, TrackStatus::kTracked);
  expect_finite(g);
  EXPECT_EQ(g.predicted[5], 1);
  EXPECT_EQ(g.num_predicted, 1);
  EXPECT_EQ(g.fingers_corrected, 4);
  // The hidden tip continues near its last observed position (the pose barely changed).
  const Eigen::Vector3f last(f.p_W[15], f.p_W[16], f.p_W[17]), now(g.p_W[15], g.p_W[16], g.p_W[17]);
  EXPECT_LT((now - last).norm(), 0.02f);
}

TEST(Tracker, PostprocessingCanBeSwitchedOff) {
  TrackerOptions opt;
  opt.postprocess_fingers = false;
  const ModelBundle b = reference_bundle();
  Tracker tr(b, opt);
  Capture c(b.hand_model);
  c.pose(1.0);
  EXPECT_EQ(tr.update(0.0, c.p.data(), c.vis.data(), 9).fingers_corrected, 0);
}

TEST(Tracker, HoldsTheLastPoseWhenTooFewMarkersAreVisible) {
  const ModelBundle b = reference_bundle();
  Tracker tr(b);
  Capture c(b.hand_model);
  c.pose(0.0);
  for (int m = 0; m < 9; ++m) c.hide(m);
  const TrackerFrame& none = tr.update(0.0, c.p.data(), c.vis.data(), 9);
  EXPECT_EQ(none.status, TrackStatus::kNoPose);
  EXPECT_TRUE(none.pose_held());
  EXPECT_TRUE(none.X_WH.isApprox(Eigen::Isometry3d::Identity()));
  for (float a : none.angles) EXPECT_EQ(a, 0.0f);
  expect_finite(none);
  EXPECT_EQ(none.num_predicted, 9);

  c.pose(0.5);
  const TrackerFrame& f = tr.update(0.01, c.p.data(), c.vis.data(), 9);
  ASSERT_EQ(f.status, TrackStatus::kTracked);
  const Eigen::Isometry3d X = f.X_WH;
  const std::vector<float> angles = f.angles, p_W = f.p_W;

  c.pose(0.9);
  for (int m : {0, 2, 3, 4, 5, 6, 7}) c.hide(m);  // two markers left
  const TrackerFrame& h = tr.update(0.02, c.p.data(), c.vis.data(), 9);
  EXPECT_EQ(h.status, TrackStatus::kHeld);
  EXPECT_EQ(h.num_visible, 2);
  EXPECT_TRUE(h.X_WH.isApprox(X));
  EXPECT_EQ(h.angles, angles);
  expect_finite(h);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(h.p_W[3 + k], c.p[3 + k]);        // visible marker 1: as observed
    EXPECT_EQ(h.p_W[k], p_W[k]);                // hidden marker 0: last filled position
  }
  EXPECT_EQ(h.predicted[0], 1);
  EXPECT_EQ(h.predicted[1], 0);

  // Back to full view: tracked again.
  c.pose(1.0);
  EXPECT_EQ(tr.update(0.03, c.p.data(), c.vis.data(), 9).status, TrackStatus::kTracked);
  tr.reset();
  EXPECT_EQ(tr.last().status, TrackStatus::kNoPose);
  EXPECT_EQ(tr.update(0.0, c.p.data(), c.vis.data(), 9).frame_index, 0);
}

TEST(Tracker, RejectsBadInputAndNeverReturnsNaN) {
  const ModelBundle b = reference_bundle();
  Tracker tr(b);
  Capture c(b.hand_model);
  c.pose(0.2);
  try {
    tr.update(0.0, c.p.data(), c.vis.data(), 8);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 0: 8 markers given, the model tracks 9"),
              std::string::npos)
        << e.what();
  }
  tr.update(1.0, c.p.data(), c.vis.data(), 9);
  try {
    tr.update(0.5, c.p.data(), c.vis.data(), 9);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("goes backwards"), std::string::npos) << e.what();
  }
  EXPECT_THROW(tr.update(std::nan(""), c.p.data(), c.vis.data(), 9), core::InputError);
  EXPECT_THROW(tr.update(2.0, nullptr, c.vis.data(), 9), core::InputError);
  // The failed calls left the state alone: same timestamp is fine, frame count continues.
  EXPECT_EQ(tr.update(1.0, c.p.data(), c.vis.data(), 9).frame_index, 1);

  // Garbage claimed visible: NaN, infinity, absurd magnitudes are treated as occluded.
  std::vector<float> p = c.p;
  p[3 * 4] = std::numeric_limits<float>::quiet_NaN();
  p[3 * 6 + 1] = std::numeric_limits<float>::infinity();
  p[3 * 7 + 2] = 1e30f;
  const TrackerFrame& f = tr.update(1.01, p.data(), c.vis.data(), 9);
  EXPECT_EQ(f.status, TrackStatus::kTracked);
  EXPECT_EQ(f.num_visible, 6);
  EXPECT_EQ(f.visible[4], 0);
  EXPECT_EQ(f.predicted[7], 1);
  expect_finite(f);
  // Everything NaN and "visible".
  std::vector<float> nan(27, std::numeric_limits<float>::quiet_NaN());
  const TrackerFrame& g = tr.update(1.02, nan.data(), c.vis.data(), 9);
  EXPECT_EQ(g.status, TrackStatus::kHeld);
  expect_finite(g);
  // Large but finite coordinates (a capture volume far from the origin) still track.
  std::vector<float> far = c.p;
  for (int m = 0; m < 9; ++m) far[3 * m] += 2000.0f;
  const TrackerFrame& h = tr.update(1.03, far.data(), c.vis.data(), 9);
  EXPECT_EQ(h.status, TrackStatus::kTracked);
  expect_finite(h);
}

TEST(Tracker, MarkersThatCannotBelongToTheHandCountAsOccluded) {
  const ModelBundle b = reference_bundle();
  Tracker tr(b);
  Capture c(b.hand_model);
  c.pose(0.4);
  const TrackerFrame& f = tr.update(0.0, c.p.data(), c.vis.data(), 9);
  ASSERT_EQ(f.status, TrackStatus::kTracked);
  EXPECT_EQ(f.num_outliers, 0);
  EXPECT_FALSE(f.alignment_rejected);

  // A fingertip (LMIF, marker 5) half a metre away: rejected, filled, not pointed at.
  std::vector<float> p = c.p;
  p[3 * 5 + 1] += 0.5f;
  const TrackerFrame& g = tr.update(0.01, p.data(), c.vis.data(), 9);
  ASSERT_EQ(g.status, TrackStatus::kTracked);
  EXPECT_EQ(g.num_outliers, 1);
  EXPECT_EQ(g.num_visible, 8);
  EXPECT_EQ(g.visible[5], 0);
  EXPECT_EQ(g.predicted[5], 1);
  EXPECT_EQ(g.fingers_corrected, 4);
  const Eigen::Vector3f truth(c.p[15], c.p[16], c.p[17]), filled(g.p_W[15], g.p_W[16], g.p_W[17]);
  EXPECT_LT((filled - truth).norm(), 0.05f);
  expect_finite(g);
  const std::vector<float> angles = g.angles;

  // One of the three alignment markers 5 cm off (away from another, so that the distances
  // between them change; along the normal of their plane three markers cannot tell): which
  // one is wrong cannot be told: held.
  p = c.p;
  const Eigen::Vector3f away =
      (Eigen::Vector3f(p[0], p[1], p[2]) - Eigen::Vector3f(p[3], p[4], p[5])).normalized();
  for (int k = 0; k < 3; ++k) p[k] += 0.05f * away[k];
  const TrackerFrame& h = tr.update(0.02, p.data(), c.vis.data(), 9);
  EXPECT_EQ(h.status, TrackStatus::kHeld);
  EXPECT_TRUE(h.alignment_rejected);
  EXPECT_EQ(h.angles, angles);
  EXPECT_EQ(h.num_outliers, 9);  // nothing of the frame is used
  EXPECT_EQ(h.num_predicted, 9);
  // All markers at one point: no template fits either.
  for (int m = 1; m < 9; ++m)
    for (int k = 0; k < 3; ++k) p[3 * m + k] = p[k];
  EXPECT_TRUE(tr.update(0.03, p.data(), c.vis.data(), 9).alignment_rejected);

  // Switched off: the far fingertip is used as observed.
  TrackerOptions off;
  off.reject_outliers = false;
  Tracker raw(b, off);
  p = c.p;
  p[3 * 5 + 1] += 0.5f;
  const TrackerFrame& r = raw.update(0.0, p.data(), c.vis.data(), 9);
  EXPECT_EQ(r.num_outliers, 0);
  EXPECT_EQ(r.visible[5], 1);
}

TEST(Tracker, OneBadAlignmentMarkerOfFourIsRejected) {
  // The random bundle with a fourth alignment marker; no hand model (only the rigid test).
  ModelBundle b = testing::random_bundle(3);
  b.alignment_markers = {0, 1, 2, 3};
  Tracker tr(b);
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(0.7f, Eigen::Vector3f(0.3f, 1.0f, -0.2f).normalized()).toRotationMatrix();
  std::vector<float> p(15);
  for (int m = 0; m < 5; ++m) {
    const Eigen::Vector3f w = R * b.template_H.col(m) + Eigen::Vector3f(0.2f, 1.1f, 0.3f);
    for (int k = 0; k < 3; ++k) p[3 * m + k] = w[k];
  }
  const std::vector<uint8_t> vis(5, 1);
  const TrackerFrame& f = tr.update(0.0, p.data(), vis.data(), 5);
  EXPECT_EQ(f.status, TrackStatus::kTracked);
  EXPECT_EQ(f.num_outliers, 0);
  p[3 * 1 + 2] += 0.1f;  // A1 off by 10 cm
  const TrackerFrame& g = tr.update(0.01, p.data(), vis.data(), 5);
  EXPECT_EQ(g.status, TrackStatus::kTracked);
  EXPECT_EQ(g.num_outliers, 1);
  EXPECT_EQ(g.visible[1], 0);
  EXPECT_FALSE(g.alignment_rejected);
  p[3 * 2] -= 0.1f;  // and A2: no single marker explains the misfit
  EXPECT_TRUE(tr.update(0.02, p.data(), vis.data(), 5).alignment_rejected);
  // Without a hand model the angles are not limited.
  EXPECT_TRUE(tr.joint_lower().empty());
}

TEST(Tracker, AHandOfAnotherSizeIsReanchoredOnItsOwnRigidDistances) {
  // The random bundle's markers 1.3 times farther apart (the alignment distances change by
  // 2.0-2.9 cm, beyond the 2 cm tolerance), 100 frames/s, a slow rotation.
  const ModelBundle b = testing::random_bundle(3);
  auto frame = [&](int i, float scale, std::vector<float>* p) {
    const Eigen::Matrix3f R = Eigen::AngleAxisf(0.3f + 0.002f * float(i), Eigen::Vector3f(0.3f, 1.0f, -0.2f).normalized())
                                  .toRotationMatrix();
    p->resize(15);
    for (int m = 0; m < 5; ++m) {
      const Eigen::Vector3f w = R * (scale * b.template_H.col(m)) + Eigen::Vector3f(0.2f, 1.1f, 0.3f);
      for (int k = 0; k < 3; ++k) (*p)[3 * m + k] = w[k];
    }
  };
  const std::vector<uint8_t> vis(5, 1);
  std::vector<float> p;
  TrackerOptions never;
  never.alignment_reanchor_s = 0.0;
  Tracker fixed(b, never), tr(b);
  int first_tracked = -1;
  for (int i = 0; i < 60; ++i) {
    frame(i, 1.3f, &p);
    EXPECT_TRUE(fixed.update(0.01 * i, p.data(), vis.data(), 5).alignment_rejected) << i;
    const TrackerFrame& f = tr.update(0.01 * i, p.data(), vis.data(), 5);
    if (first_tracked < 0 && f.status == TrackStatus::kTracked) first_tracked = i;
    if (first_tracked >= 0) {
      EXPECT_EQ(f.status, TrackStatus::kTracked) << i;
    }
  }
  EXPECT_EQ(first_tracked, 25);  // the first rejected frame of a run 0.25 s long
  // A spike on one alignment marker is not the subject's: held, and tracked again after it
  // on the re-anchored distances.
  for (int i = 60; i < 63; ++i) {
    frame(i, 1.3f, &p);
    p[3 * 1 + 2] += 0.05f;
    EXPECT_TRUE(tr.update(0.01 * i, p.data(), vis.data(), 5).alignment_rejected) << i;
  }
  frame(63, 1.3f, &p);
  EXPECT_EQ(tr.update(0.63, p.data(), vis.data(), 5).status, TrackStatus::kTracked);
  // reset() is a new stream, maybe another subject: the template's distances again.
  tr.reset();
  frame(64, 1.3f, &p);
  EXPECT_TRUE(tr.update(0.0, p.data(), vis.data(), 5).alignment_rejected);
  // A hand of the template's size keeps being tracked from its first frame.
  Tracker same(b);
  frame(0, 1.0f, &p);
  EXPECT_EQ(same.update(0.0, p.data(), vis.data(), 5).status, TrackStatus::kTracked);
  // One slipped marker of four keeps being the outlier: the other three fit the template.
  ModelBundle b4 = b;
  b4.alignment_markers = {0, 1, 2, 3};
  Tracker four(b4);
  for (int i = 0; i < 60; ++i) {
    frame(i, 1.0f, &p);
    p[3 * 1 + 2] += 0.05f;
    const TrackerFrame& f = four.update(0.01 * i, p.data(), vis.data(), 5);
    EXPECT_EQ(f.status, TrackStatus::kTracked) << i;
    EXPECT_EQ(f.num_outliers, 1) << i;
  }
  // Twice the template's distances is another object, never re-anchored.
  Tracker huge(b);
  for (int i = 0; i < 60; ++i) {
    frame(i, 2.1f, &p);
    EXPECT_TRUE(huge.update(0.01 * i, p.data(), vis.data(), 5).alignment_rejected) << i;
  }
}

TEST(Tracker, AnglesStayWithinTheHandModelLimits) {
  // A joint network that overshoots by far: every angle clamped to its limit, and the filled
  // markers from a marker network that puts them metres away pulled back within reach.
  ModelBundle b = reference_bundle();
  b.joint_norm.output_std = Eigen::VectorXf::Constant(b.num_joints(), 1000.0f);
  b.joint_norm.output_mean = Eigen::VectorXf::Zero(b.num_joints());
  b.marker_norm.output_mean = Eigen::VectorXf::Zero(27);
  b.marker_norm.output_std = Eigen::VectorXf::Constant(27, 50.0f);
  Tracker tr(b);
  const std::vector<float>& lo = tr.joint_lower();
  const std::vector<float>& hi = tr.joint_upper();
  ASSERT_EQ(lo.size(), size_t(tr.num_joints()));
  Capture c(b.hand_model);
  int clamped = 0, limited = 0;
  for (int i = 0; i < 20; ++i) {
    c.pose(0.1 * i);
    if (i % 2) c.hide(5 + i % 4);
    const TrackerFrame& f = tr.update(0.01 * i, c.p.data(), c.vis.data(), 9);
    ASSERT_EQ(f.status, TrackStatus::kTracked);
    expect_finite(f);
    for (int j = 0; j < tr.num_joints(); ++j) {
      EXPECT_GE(f.angles[j], lo[j]);
      EXPECT_LE(f.angles[j], hi[j]);
    }
    clamped += f.num_angles_clamped;
    limited += f.num_filled_limited;
    if (i % 2) {
      // Within reach: a fingertip is never farther than a finger's length from the wrist.
      const int m = 5 + i % 4;
      const Eigen::Vector3d filled(f.p_W[3 * m], f.p_W[3 * m + 1], f.p_W[3 * m + 2]);
      EXPECT_LT((filled - c.X_WH.translation()).norm(), 0.3);
    }
  }
  EXPECT_GT(clamped, 100);
  EXPECT_EQ(limited, 10);
}

TEST(Tracker, BadModelsAndOptionsAreInputErrors) {
  testing::TempDir dir;
  EXPECT_THROW(Tracker(dir.file("nope.pt")), core::InputError);
  TrackerOptions o;
  o.offset_cap_m = -1;
  try {
    o.validate();
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("offset_cap_m = -1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Tracker(testing::random_bundle(), o), core::InputError);
  // A hand model without the predicted joints.
  ModelBundle b = reference_bundle();
  b.joint_names[0] = "elbow.x";
  EXPECT_THROW(Tracker{b}, core::InputError);
}

// Heap allocations in 230 frames of changing occlusions and holds, after a warm-up over
// every path; *held / *tracked count the frames of each kind.
long allocations_per_run(const ModelBundle& b, const TrackerOptions& opt, int* held, int* tracked) {
  Tracker tr(b, opt);
  Capture c(b.hand_model);
  double t = 0.0;
  // Capture::pose allocates nothing once its vectors have their size, but keep it outside
  // the counted region anyway by preparing frames first.
  auto prepare = [&](int i) {
    c.pose(0.05 * i);
    const int pattern = i % 23;
    if (pattern >= 5 && pattern < 10) c.hide(5);
    if (pattern >= 8 && pattern < 14) c.hide(8);
    if (pattern >= 11 && pattern < 13) c.hide(0);
    if (pattern == 17)
      for (int m = 0; m < 8; ++m) c.hide(m);  // hold
  };
  for (int i = 0; i < 30; ++i) {
    prepare(i);
    tr.update(t += 0.01, c.p.data(), c.vis.data(), 9);
  }
  *held = *tracked = 0;
  long allocs = 0;
  for (int i = 30; i < 260; ++i) {
    prepare(i);
    // A gap longer than max_gap_s now and then: the restart path too.
    t += i % 97 == 0 ? 1.5 : 0.01;
    g_allocs = 0;
    g_count_allocs = true;
    const TrackStatus st = tr.update(t, c.p.data(), c.vis.data(), 9).status;
    g_count_allocs = false;
    allocs += g_allocs;
    *held += st == TrackStatus::kHeld;
    *tracked += st == TrackStatus::kTracked;
  }
  return allocs;
}

TEST(Tracker, NoHeapAllocationPerFrame) {
  if (!FT_COUNT_ALLOCS) GTEST_SKIP() << "allocation counting is off under AddressSanitizer";
  const ModelBundle mlp = reference_bundle();
  // The recurrent marker net of the default size (one GRU layer of 128), offsets on and off.
  const ModelBundle gru = testing::with_random_gru(mlp, {128}, 5);
  // A temporal convolution of 6 layers of 64 (receptive field 64 frames).
  const ModelBundle tcn = testing::with_random_tcn(mlp, {64, 64, 64, 64, 64, 64}, 6);
  for (const ModelBundle* b : {&mlp, &gru, &tcn})
    for (bool offsets : {true, false}) {
      TrackerOptions opt;
      opt.use_offsets = offsets;
      int held = 0, tracked = 0;
      EXPECT_EQ(allocations_per_run(*b, opt, &held, &tracked), 0)
          << "heap allocations in " << (held + tracked) << " frames, " << to_string(b->marker_kind())
          << " marker net, offsets " << offsets;
      EXPECT_GT(held, 5);
      EXPECT_GT(tracked, 200);
    }
  // The counter itself works.
  g_allocs = 0;
  g_count_allocs = true;
  std::vector<int>* v = new std::vector<int>(100);
  g_count_allocs = false;
  delete v;
  EXPECT_GE(g_allocs.load(), 1);
}

}  // namespace
}  // namespace fingertrack::runtime
