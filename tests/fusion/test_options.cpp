#include "fingertrack/fusion/options.h"

#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

std::string error_of(const FusionOptions& o) {
  return fingertrack::testing::error_of([&] { o.validate(); });
}

TEST(FusionOptions, DefaultsAreValid) { EXPECT_NO_THROW(FusionOptions{}.validate()); }

TEST(FusionOptions, ValidateNamesFieldValueAndRule) {
  FusionOptions o;
  o.marker_sigma_m = -1;
  std::string msg = error_of(o);
  EXPECT_NE(msg.find("marker_sigma_m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("-1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("positive"), std::string::npos) << msg;

  o = FusionOptions{};
  o.up_axis = 3;
  msg = error_of(o);
  EXPECT_NE(msg.find("up_axis"), std::string::npos) << msg;

  o = FusionOptions{};
  o.calibration.num_frames = 2;  // below min_frames
  msg = error_of(o);
  EXPECT_NE(msg.find("calibration.num_frames"), std::string::npos) << msg;

  o = FusionOptions{};
  o.valid.max_marker_rms_m = 0;
  msg = error_of(o);
  EXPECT_NE(msg.find("valid.max_marker_rms_m"), std::string::npos) << msg;

  o = FusionOptions{};
  o.offset.min_correlation = 2;
  msg = error_of(o);
  EXPECT_NE(msg.find("min_correlation"), std::string::npos) << msg;

  o = FusionOptions{};
  o.glove_sigma_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of(o).find("glove_sigma_rad"), std::string::npos);
}

TEST(FusionOptions, ParsesEnumsAndRejectsUnknownWords) {
  EXPECT_EQ(parse_loss_type("Huber", "x"), LossType::kHuber);
  EXPECT_EQ(parse_loss_type("cauchy", "x"), LossType::kCauchy);
  EXPECT_EQ(parse_linear_solver("qr", "x"), LinearSolver::kDenseQr);
  EXPECT_EQ(parse_linear_solver("sparse", "x"), LinearSolver::kSparseNormalCholesky);
  EXPECT_EQ(parse_scale_mode("segment", "x"), ScaleMode::kPerSegment);
  for (auto m : {ScaleMode::kNone, ScaleMode::kPerFinger, ScaleMode::kPerSegment})
    EXPECT_EQ(parse_scale_mode(to_string(m), "x"), m);
  try {
    parse_linear_solver("lu", "--solver");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--solver"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("lu"), std::string::npos);
  }
  EXPECT_THROW(parse_loss_type("l1", "x"), core::InputError);
  EXPECT_THROW(parse_scale_mode("bone", "x"), core::InputError);
}

}  // namespace
}  // namespace fingertrack::fusion
