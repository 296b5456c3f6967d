// The runtime Tracker as an evaluation method: name mapping and layout errors.
#include "fingertrack/eval/tracker_method.h"

#include <gtest/gtest.h>

#include "eval_test_data.h"
#include "fingertrack/core/error.h"
#include "fingertrack/eval/evaluate.h"

namespace fingertrack::eval {
namespace {

TEST(CompareNames, SaysWhatDiffers) {
  EXPECT_EQ(compare_names({"a", "b"}, {"b", "a"}, "markers"), "");
  EXPECT_EQ(compare_names({"a", "b"}, {"a", "c"}, "markers"),
            "model expects markers the dataset lacks: b; dataset markers the model does not "
            "know: c");
}

TEST(TrackerMethod, DatasetOrderDoesNotMatter) {
  std::vector<std::string> notes;
  const runtime::ModelBundle b =
      load_reference_bundle(fingertrack::testing::shared_data("pavllo2018"), "", &notes);
  io::Session s = testdata::make_session("S1_01", "S1", 30);
  const EvalSequence q = sequence_from_session(s, AngleSource::kAuto, "mem");
  // The same session with markers and joints listed in reverse order.
  EvalSequence r = q;
  std::reverse(r.marker_names.begin(), r.marker_names.end());
  std::reverse(r.joint_names.begin(), r.joint_names.end());
  const int M = q.num_markers(), J = q.num_joints();
  for (int64_t t = 0; t < q.num_frames; ++t) {
    for (int m = 0; m < M; ++m)
      for (int k = 0; k < 3; ++k) r.p_W[(t * M + m) * 3 + k] = q.p_W[(t * M + (M - 1 - m)) * 3 + k];
    for (int j = 0; j < J; ++j) r.angles[t * J + j] = q.angles[t * J + (J - 1 - j)];
  }
  TrackerMethod a("a", b, runtime::TrackerOptions{}), c("c", b, runtime::TrackerOptions{});
  a.reset(q);
  c.reset(r);
  std::vector<double> pa(3 * M), pc(3 * M), ja(J), jc(J);
  std::vector<uint8_t> vis(M, 1);
  vis[5] = 0;
  std::vector<uint8_t> vis_r(vis.rbegin(), vis.rend());
  for (int64_t t = 0; t < q.num_frames; ++t) {
    a.step(q.time[t], q.frame_p_W(t), vis.data(), pa.data(), ja.data());
    c.step(r.time[t], r.frame_p_W(t), vis_r.data(), pc.data(), jc.data());
    for (int m = 0; m < M; ++m)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(pa[3 * m + k], pc[3 * (M - 1 - m) + k]);
    for (int j = 0; j < J; ++j) {
      ASSERT_EQ(ja[j], jc[J - 1 - j]);
      ASSERT_TRUE(std::isfinite(ja[j]));
    }
  }
}

TEST(TrackerMethod, LayoutMismatchNamesTheMarker) {
  std::vector<std::string> notes;
  const runtime::ModelBundle b =
      load_reference_bundle(fingertrack::testing::shared_data("pavllo2018"), "", &notes);
  io::Session s = testdata::make_session("S1_01", "S1", 5);
  s.marker_names[2] = "XTRA";
  const EvalSequence q = sequence_from_session(s, AngleSource::kAuto, "mem");
  TrackerMethod a("a", b, runtime::TrackerOptions{});
  try {
    a.reset(q);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lacks: WHARHAR"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not know: XTRA"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fingertrack::eval
