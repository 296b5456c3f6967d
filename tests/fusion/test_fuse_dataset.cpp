// summarize_dataset: the frame-weighted pooling of per-session angle errors.
#include "fingertrack/fusion/fuse_dataset.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/error.h"

namespace fingertrack::fusion {
namespace {

FusionSummary session(int64_t frames, double rmse, double mae, bool glove) {
  FusionSummary s;
  s.session = "s" + std::to_string(frames);
  s.frames = frames;
  s.valid_frames = frames - 1;
  s.tracking_time_s = 0.5;
  s.calibration.time_s = double(frames) / 100.0;
  s.fused.available = true;
  s.fused.frames = frames;
  s.fused.rmse_deg = rmse;
  s.fused.mae_deg = mae;
  s.glove_only.available = glove;
  s.glove_only.frames = frames;
  s.glove_only.rmse_deg = 2 * rmse;
  s.glove_only.mae_deg = 2 * mae;
  return s;
}

TEST(SummarizeDataset, PoolsBySquaredErrorAndFrames) {
  const DatasetFusionSummary d = summarize_dataset("set", {session(100, 1.0, 0.5, true), session(300, 3.0, 2.0, false)});
  EXPECT_EQ(d.frames, 400);
  EXPECT_EQ(d.valid_frames, 398);
  EXPECT_DOUBLE_EQ(d.tracking_cpu_s, 1.0);
  EXPECT_DOUBLE_EQ(d.calibration_max_s, 3.0);
  EXPECT_EQ(d.fused.frames, 400);
  EXPECT_NEAR(d.fused.rmse_deg, std::sqrt((1.0 * 100 + 9.0 * 300) / 400), 1e-12);  // not the mean of RMSEs
  EXPECT_NEAR(d.fused.mae_deg, (0.5 * 100 + 2.0 * 300) / 400, 1e-12);
  EXPECT_EQ(d.glove_only.frames, 100);  // only the session that had it
  EXPECT_NEAR(d.glove_only.rmse_deg, 2.0, 1e-12);
  EXPECT_EQ(d.ik.frames, 0);
  const std::string text = d.to_text();
  EXPECT_NE(text.find("dataset set: 2 sessions, 400 frames, 398 valid"), std::string::npos) << text;
  EXPECT_NE(text.find("fused            RMSE 2.65 deg"), std::string::npos) << text;
  EXPECT_EQ(text.find("markers-only IK"), std::string::npos) << text;
}

TEST(FuseDataset, RefusesBadOptionsAndMissingManifests) {
  DatasetFuseOptions o;
  o.jobs = -1;
  EXPECT_THROW(o.validate(), core::InputError);
  o.jobs = 1;
  EXPECT_THROW(fuse_dataset("/nonexistent-dir-for-test", FusionOptions{}, o), core::InputError);
}

}  // namespace
}  // namespace fingertrack::fusion
