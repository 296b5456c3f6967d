#include "fingertrack/learn/augmentation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <set>

#include "fingertrack/core/alignment.h"
#include "fingertrack/runtime/object_space.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

// The small dataset, loaded once for every test here.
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

MarkerSampleLayout layout_of(const TrainingSet& ds, bool mask = false) {
  MarkerSampleLayout l;
  l.template_H = ds.template_H;
  l.alignment_markers = ds.alignment_markers;
  l.inputs.marker_input_mask = mask;
  return l;
}

struct Sample {
  std::vector<uint8_t> visible = std::vector<uint8_t>(9);
  std::vector<float> input = std::vector<float>(36), target = std::vector<float>(27);
};

TEST(Augmentation, DroppedCountsFollowTheConfiguredDistribution) {
  const TrainingSet& ds = dataset();
  const OcclusionOptions opt;  // reference {1: .70, 2: .17, 3: .08, 4: .05}
  const OcclusionSampler sampler(opt, layout_of(ds), ds.marker_names, {}, "test");
  Rng rng(5);
  std::map<int, int> histogram;
  Sample s;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const float* p = &ds.train.markers_O[size_t(i % ds.train.frames) * 27];
    const int k = sampler.sample(p, rng, s.visible.data(), s.input.data(), s.target.data());
    int hidden = 0;
    for (uint8_t v : s.visible) hidden += v == 0;
    ASSERT_EQ(hidden, k);
    ++histogram[k];
  }
  EXPECT_EQ(histogram.count(0), 0u);
  EXPECT_NEAR(histogram[1] / double(n), 0.70, 0.015);
  EXPECT_NEAR(histogram[2] / double(n), 0.17, 0.015);
  EXPECT_NEAR(histogram[3] / double(n), 0.08, 0.01);
  EXPECT_NEAR(histogram[4] / double(n), 0.05, 0.01);
}

TEST(Augmentation, SampleIsRealignedOnTheVisibleMarkers) {
  const TrainingSet& ds = dataset();
  const MarkerSampleLayout layout = layout_of(ds);
  const float* p = &ds.train.markers_O[size_t(17) * 27];
  std::vector<uint8_t> vis(9, 1);
  vis[0] = vis[5] = 0;  // an alignment marker and a fingertip
  Sample s;
  ASSERT_TRUE(make_marker_sample(layout, p, vis.data(), s.input.data(), s.target.data()));
  // Occluded inputs are 0; visible inputs equal the target (same object space).
  for (int m = 0; m < 9; ++m)
    for (int k = 0; k < 3; ++k) {
      if (!vis[size_t(m)]) EXPECT_EQ(s.input[size_t(3 * m + k)], 0.0f);
      else EXPECT_FLOAT_EQ(s.input[size_t(3 * m + k)], s.target[size_t(3 * m + k)]);
    }
  // The visible markers are optimally aligned to the template: aligning them again gives
  // the identity (they were aligned on exactly these markers, not on all or on the
  // alignment markers).
  Eigen::Matrix3Xd src(3, 7), dst(3, 7);
  int c = 0;
  for (int m = 0; m < 9; ++m) {
    if (!vis[size_t(m)]) continue;
    src.col(c) = ds.template_H.col(m).cast<double>();
    for (int k = 0; k < 3; ++k) dst(k, c) = s.input[size_t(3 * m + k)];
    ++c;
  }
  const core::Alignment X = core::align_points(src, dst);
  EXPECT_LT((X.R - Eigen::Matrix3d::Identity()).norm(), 1e-5);
  EXPECT_LT(X.t.norm(), 1e-6);
  // Different from the stored frame, which was aligned on the alignment markers.
  double diff = 0;
  for (int i = 0; i < 27; ++i) diff = std::max(diff, double(std::abs(s.target[size_t(i)] - p[i])));
  EXPECT_GT(diff, 1e-4);
}

TEST(Augmentation, SampleDoesNotDependOnWhereTheHandWas) {
  const TrainingSet& ds = dataset();
  const MarkerSampleLayout layout = layout_of(ds);
  const float* p = &ds.train.markers_O[size_t(40) * 27];
  const Eigen::Isometry3d X = Eigen::Translation3d(0.3, -1.0, 2.0) *
                              Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized());
  std::vector<float> moved(27);
  for (int m = 0; m < 9; ++m) {
    const Eigen::Vector3d q = X * Eigen::Vector3d(p[3 * m], p[3 * m + 1], p[3 * m + 2]);
    for (int k = 0; k < 3; ++k) moved[size_t(3 * m + k)] = float(q[k]);
  }
  std::vector<uint8_t> vis(9, 1);
  vis[3] = vis[8] = 0;
  Sample a, b;
  ASSERT_TRUE(make_marker_sample(layout, p, vis.data(), a.input.data(), a.target.data()));
  ASSERT_TRUE(make_marker_sample(layout, moved.data(), vis.data(), b.input.data(), b.target.data()));
  for (int i = 0; i < 27; ++i) {
    EXPECT_NEAR(a.input[size_t(i)], b.input[size_t(i)], 2e-6);
    EXPECT_NEAR(a.target[size_t(i)], b.target[size_t(i)], 2e-6);
  }
}

TEST(Augmentation, MaskInputsAreAppended) {
  const TrainingSet& ds = dataset();
  const MarkerSampleLayout layout = layout_of(ds, true);
  EXPECT_EQ(layout.input_size(), 36);
  std::vector<uint8_t> vis(9, 1);
  vis[6] = 0;
  Sample s;
  ASSERT_TRUE(make_marker_sample(layout, &ds.train.markers_O[0], vis.data(), s.input.data(),
                                 s.target.data()));
  for (int m = 0; m < 9; ++m) EXPECT_EQ(s.input[size_t(27 + m)], m == 6 ? 0.0f : 1.0f);
}

TEST(Augmentation, NeverBelowMinimumNorProtectedOrUndroppable) {
  const TrainingSet& ds = dataset();
  OcclusionOptions opt;
  opt.counts = {{6, 1.0}};  // as many as 9 - min_visible allows
  opt.min_visible = 3;
  const OcclusionSampler wide(opt, layout_of(ds), ds.marker_names, {}, "test");
  opt.counts = {{2, 1.0}, {3, 1.0}};
  opt.protected_markers = {"LEHAL", "LTHF"};
  const OcclusionSampler guarded(opt, layout_of(ds), ds.marker_names, {}, "test");
  opt.protected_markers.clear();
  opt.droppable = {"LRIF", "LBAF", "LMIF", "LINF"};
  const OcclusionSampler tips(opt, layout_of(ds), ds.marker_names, {}, "test");
  Rng rng(9);
  Sample s;
  for (int i = 0; i < 3000; ++i) {
    const float* p = &ds.train.markers_O[size_t(i % ds.train.frames) * 27];
    wide.sample(p, rng, s.visible.data(), s.input.data(), s.target.data());
    int shown = 0;
    for (uint8_t v : s.visible) shown += v;
    ASSERT_GE(shown, 3);
    guarded.sample(p, rng, s.visible.data(), s.input.data(), s.target.data());
    ASSERT_EQ(s.visible[1], 1);  // LEHAL
    ASSERT_EQ(s.visible[8], 1);  // LTHF
    tips.sample(p, rng, s.visible.data(), s.input.data(), s.target.data());
    for (int m : {0, 1, 2, 7, 8}) ASSERT_EQ(s.visible[size_t(m)], 1) << m;
  }
}

TEST(Augmentation, CountsTheLayoutCannotHonourAreRejected) {
  const TrainingSet& ds = dataset();
  OcclusionOptions opt;
  opt.counts = {{7, 1.0}};
  std::string msg = error_of([&] { OcclusionSampler(opt, layout_of(ds), ds.marker_names, {}, "cfg"); });
  EXPECT_NE(msg.find("at most 6"), std::string::npos) << msg;
  opt.counts = {{2, 1.0}};
  opt.droppable = {"LMIF"};
  msg = error_of([&] { OcclusionSampler(opt, layout_of(ds), ds.marker_names, {}, "cfg"); });
  EXPECT_NE(msg.find("at most 1"), std::string::npos) << msg;
  opt.droppable = {"NOPE"};
  msg = error_of([&] { OcclusionSampler(opt, layout_of(ds), ds.marker_names, {}, "cfg"); });
  EXPECT_NE(msg.find("NOPE"), std::string::npos) << msg;
}

TEST(Augmentation, DegenerateAlignmentsAreNeverProduced) {
  // Five markers: three on a line and two off it. Dropping both off-line markers would
  // leave a collinear set; the sampler must redraw.
  MarkerSampleLayout layout;
  layout.template_H.resize(3, 5);
  layout.template_H << 0, 0.05f, 0.10f, 0.02f, 0.06f,  //
      0, 0, 0, 0.04f, -0.03f,                          //
      0, 0, 0, 0.01f, 0.02f;
  layout.alignment_markers = {0, 1, 3};
  const std::vector<std::string> names = {"a", "b", "c", "d", "e"};
  OcclusionOptions opt;
  opt.counts = {{2, 1.0}};
  const OcclusionSampler sampler(opt, layout, names, {}, "test");
  std::vector<float> p(15);
  for (int m = 0; m < 5; ++m)
    for (int k = 0; k < 3; ++k) p[size_t(3 * m + k)] = layout.template_H(k, m);
  Rng rng(3);
  std::vector<uint8_t> vis(5);
  std::vector<float> in(15), out(15);
  int samples_with_two = 0;
  for (int i = 0; i < 2000; ++i) {
    const int k = sampler.sample(p.data(), rng, vis.data(), in.data(), out.data());
    ASSERT_FALSE(vis[3] == 0 && vis[4] == 0) << "collinear visible set at sample " << i;
    samples_with_two += k == 2;
  }
  EXPECT_EQ(samples_with_two, 2000);  // redrawn, not dropped fewer
}

TEST(Augmentation, RecordedModeDrawsRecordedOcclusions) {
  const TrainingSet& ds = dataset();
  OcclusionOptions opt;
  opt.mode = OcclusionMode::kRecorded;
  const OcclusionSampler sampler(opt, layout_of(ds), ds.marker_names, ds.train_visibility, "test");
  std::set<std::vector<uint8_t>> recorded;
  for (const VisibilityPattern& p : ds.train_visibility) recorded.insert(p.visible);
  Rng rng(11);
  Sample s;
  std::set<std::vector<uint8_t>> seen;
  for (int i = 0; i < 2000; ++i) {
    const int k = sampler.sample(&ds.train.markers_O[size_t(i % ds.train.frames) * 27], rng,
                                 s.visible.data(), s.input.data(), s.target.data());
    ASSERT_EQ(k, 1);  // the synthetic sessions hide one marker at a time
    ASSERT_TRUE(recorded.count(s.visible)) << "not a recorded pattern";
    seen.insert(s.visible);
  }
  EXPECT_GE(seen.size(), 8u);  // most of the 9 single-marker occlusions appear
  // Nothing left to draw when no marker may be dropped.
  opt.droppable = {"LEHAL"};
  opt.protected_markers = {"LEHAL"};
  const std::string msg =
      error_of([&] { OcclusionSampler(opt, layout_of(ds), ds.marker_names, ds.train_visibility, "cfg"); });
  EXPECT_NE(msg.find("recorded"), std::string::npos) << msg;
}

TEST(Augmentation, ShuffleIsASeededPermutation) {
  Rng a(42), b(42), c(43);
  std::vector<int64_t> x, y, z;
  shuffle_indices(a, &x, 1000);
  shuffle_indices(b, &y, 1000);
  shuffle_indices(c, &z, 1000);
  EXPECT_EQ(x, y);
  EXPECT_NE(x, z);
  std::vector<int64_t> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  for (int64_t i = 0; i < 1000; ++i) ASSERT_EQ(sorted[size_t(i)], i);
  EXPECT_NE(core::derive_seed(1, 1), core::derive_seed(1, 2));
  EXPECT_NE(core::derive_seed(1, 1), core::derive_seed(2, 1));
}

TEST(Augmentation, ValidationSetIsSeeded) {
  const TrainingSet& ds = dataset();
  const MarkerSampleLayout layout = layout_of(ds);
  const OcclusionSampler sampler(OcclusionOptions{}, layout, ds.marker_names, {}, "test");
  const MarkerSampleSet a = make_marker_sample_set(layout, &sampler, ds.val, 2, 7);
  const MarkerSampleSet b = make_marker_sample_set(layout, &sampler, ds.val, 2, 7);
  const MarkerSampleSet c = make_marker_sample_set(layout, &sampler, ds.val, 2, 8);
  EXPECT_EQ(a.samples, 2 * ds.val.frames);
  EXPECT_EQ(a.inputs, b.inputs);
  EXPECT_EQ(a.visible, b.visible);
  EXPECT_NE(a.visible, c.visible);
}

// --- Hand-shape augmentation (joint predictor) ---

ShapeAugmentOptions shape_options(double length_sd, double width_sd, double finger_sd) {
  ShapeAugmentOptions o;
  o.enabled = true;
  o.length_scale_sd = length_sd;
  o.width_scale_sd = width_sd;
  o.per_finger_scale_sd = finger_sd;
  return o;
}

TEST(ShapeAugment, LayoutComesFromTheHandModel) {
  const ShapeAugmentLayout l = make_shape_layout(dataset());
  ASSERT_EQ(l.num_markers(), dataset().num_markers());
  EXPECT_NEAR(l.length_axis.dot(-Eigen::Vector3f::UnitY()), 1.0f, 1e-6f);  // pavllo2018
  EXPECT_NEAR(l.width_axis.dot(Eigen::Vector3f::UnitZ()), 1.0f, 1e-6f);
  std::set<int> fingers;
  for (int a : dataset().alignment_markers) EXPECT_EQ(l.finger[size_t(a)], -1) << a;
  for (int m = 0; m < l.num_markers(); ++m) {
    if (l.finger[size_t(m)] < 0) continue;
    fingers.insert(l.finger[size_t(m)]);
    // The finger's root joint lies between the wrist and the rest-pose marker.
    const Eigen::Vector3f r = l.root_H.col(m), t = l.template_H.col(m);
    EXPECT_GT(r.norm(), 0.02f) << m;
    EXPECT_LT(r.dot(l.length_axis), t.dot(l.length_axis)) << m;
  }
  EXPECT_EQ(fingers.size(), 5u);  // 5 fingertips (+ the thumb's 2nd joint)
}

TEST(ShapeAugment, ScalesAboutTheWristWithTheDrawnFactors) {
  const TrainingSet& ds = dataset();
  const ShapeAugmenter aug(shape_options(0.05, 0.04, 0.02), make_shape_layout(ds));
  const ShapeAugmentLayout& l = aug.layout();
  const int M = ds.num_markers();
  ShapeFactors f;
  f.length = 1.1;
  f.width = 0.9;
  for (int k = 0; k < 5; ++k) f.finger[k] = 0.95 + 0.02 * k;
  const float* p = &ds.train.markers_O[size_t(17) * 3 * M];
  std::vector<float> out(size_t(3 * M));
  aug.scale(f, p, out.data());
  const Eigen::Vector3f L = l.length_axis, W = l.width_axis, T = L.cross(W);
  auto at = [&](const float* x, int m) { return Eigen::Vector3f(x[3 * m], x[3 * m + 1], x[3 * m + 2]); };
  for (int m = 0; m < M; ++m) {
    const int finger = l.finger[size_t(m)];
    const Eigen::Vector3f v = at(p, m), q = at(out.data(), m);
    // Palm points (a marker, or a finger's root joint) scale about the wrist: length and
    // width components, thickness kept.
    const Eigen::Vector3f base = finger < 0 ? v : Eigen::Vector3f(l.root_H.col(m));
    const Eigen::Vector3f palm = float(f.length) * base.dot(L) * L +
                                 float(f.width) * base.dot(W) * W + base.dot(T) * T;
    if (finger < 0) {
      EXPECT_LT((q - palm).norm(), 1e-6f) << m;
    } else {
      const Eigen::Vector3f expect = palm + float(f.length * f.finger[finger]) * (v - base);
      EXPECT_LT((q - expect).norm(), 1e-6f) << m;
    }
  }
  // Unit factors: the frame unchanged, also after the re-alignment (already aligned).
  std::vector<float> same(size_t(3 * M));
  aug.apply(ShapeFactors{}, p, same.data());
  for (int i = 0; i < 3 * M; ++i) EXPECT_NEAR(same[size_t(i)], p[i], 1e-5f) << i;
  // apply = scale, then rigidly re-aligned on the alignment markers.
  std::vector<float> aligned(size_t(3 * M)), expect(size_t(3 * M));
  aug.apply(f, p, aligned.data());
  const std::vector<uint8_t> all(size_t(M), 1);
  ASSERT_EQ(runtime::to_object_space(ds.template_H, out.data(), all.data(), true, ds.alignment_markers,
                            expect.data(), nullptr),
            core::AlignStatus::kOk);
  for (int i = 0; i < 3 * M; ++i) EXPECT_NEAR(aligned[size_t(i)], expect[size_t(i)], 1e-6f) << i;
  for (int a = 0; a < M; ++a)
    for (int b = a + 1; b < M; ++b)
      EXPECT_NEAR((at(aligned.data(), a) - at(aligned.data(), b)).norm(),
                  (at(out.data(), a) - at(out.data(), b)).norm(), 1e-5f);
}

TEST(ShapeAugment, FactorsAreSeededTruncatedNormals) {
  const ShapeAugmenter aug(shape_options(0.05, 0.04, 0.02), make_shape_layout(dataset()));
  Rng a(5), b(5), c(6);
  double sum[7] = {}, sq[7] = {};
  const int n = 4000;
  bool differs = false;
  for (int i = 0; i < n; ++i) {
    const ShapeFactors fa = aug.draw(a), fb = aug.draw(b), fc = aug.draw(c);
    ASSERT_EQ(fa.length, fb.length);
    ASSERT_EQ(fa.width, fb.width);
    for (int k = 0; k < 5; ++k) ASSERT_EQ(fa.finger[k], fb.finger[k]);
    differs |= fa.length != fc.length;
    const double v[7] = {fa.length, fa.width, fa.finger[0], fa.finger[1], fa.finger[2],
                         fa.finger[3], fa.finger[4]};
    const double sd[7] = {0.05, 0.04, 0.02, 0.02, 0.02, 0.02, 0.02};
    for (int k = 0; k < 7; ++k) {
      ASSERT_LE(std::abs(v[k] - 1.0), 3.0 * sd[k] + 1e-12) << k;
      sum[k] += v[k];
      sq[k] += (v[k] - 1.0) * (v[k] - 1.0);
    }
  }
  EXPECT_TRUE(differs);
  const double sd[7] = {0.05, 0.04, 0.02, 0.02, 0.02, 0.02, 0.02};
  for (int k = 0; k < 7; ++k) {
    EXPECT_NEAR(sum[k] / n, 1.0, 4.0 * sd[k] / std::sqrt(double(n))) << k;
    EXPECT_NEAR(std::sqrt(sq[k] / n), sd[k], 0.1 * sd[k]) << k;
  }
  // Zero sds: identity factors, and the same number of draws from the stream.
  const ShapeAugmenter none(shape_options(0.0, 0.0, 0.0), make_shape_layout(dataset()));
  Rng d(5), e(5);
  const ShapeFactors z = none.draw(d);
  EXPECT_EQ(z.length, 1.0);
  EXPECT_EQ(z.width, 1.0);
  for (double x : z.finger) EXPECT_EQ(x, 1.0);
  aug.draw(e);
  EXPECT_EQ(d(), e());
}

}  // namespace
}  // namespace fingertrack::learn
