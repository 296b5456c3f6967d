#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "fingertrack/fusion/fuse.h"

namespace fingertrack::fusion {
namespace {

TEST(Summary, JsonAndTextSayWhatHappened) {
  FusionSummary s;
  s.file = "S1_01.h5";
  s.session = "S1_01";
  s.frames = 100;
  s.valid_frames = 90;
  s.glove = true;
  s.invalid[size_t(InvalidReason::kAlignmentMissing)] = 7;
  s.invalid[size_t(InvalidReason::kMarkerResidual)] = 3;
  s.marker_rms_mm = 0.8;
  s.glove_rms_deg = 1.1;
  s.fused = {true, 90, 1.4, 1.0, 6.0, {}};
  s.ik = {true, 90, 8.0, 5.0, 30.0, {}};
  s.calibration.message = "calibrated on 48 frames";
  const nlohmann::json j = nlohmann::json::parse(s.to_json());
  EXPECT_EQ(j["tracking"]["invalid_frames"].get<int>(), 10);
  EXPECT_EQ(j["tracking"]["invalid_reasons"]["alignment marker missing"].get<int>(), 7);
  EXPECT_EQ(j["tracking"]["invalid_reasons"]["marker residual too large"].get<int>(), 3);
  EXPECT_DOUBLE_EQ(j["angle_error_vs_truth"]["fused"]["rmse_deg"].get<double>(), 1.4);
  EXPECT_TRUE(j["angle_error_vs_truth"]["glove_only"].is_null());
  EXPECT_FALSE(j["calibration"]["ran"].get<bool>());
  const std::string text = s.to_text();
  EXPECT_NE(text.find("90/100 valid"), std::string::npos) << text;
  EXPECT_NE(text.find("7 alignment marker missing"), std::string::npos) << text;
  EXPECT_NE(text.find("markers-only IK"), std::string::npos) << text;
}

}  // namespace
}  // namespace fingertrack::fusion
