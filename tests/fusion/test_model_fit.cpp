// fit_hand_model: the session's calibration saved as a hand model TOML that loads back to
// the calibrated geometry, closer to the subject than the template; refusals.
#include "fingertrack/fusion/model_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fingertrack/core/error.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/hand/mirror.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

TEST(ModelFit, WritesTheCalibratedGeometryAsAModelThatLoadsBack) {
  const hand::HandModel model = testing_util::pavllo_model();
  // S1: a small hand (length 0.90, width 0.92, thumb 1.03, pinky 0.97).
  const sim::SimulatedSession ss = testing_util::simulate(30.0, "S1", 31);
  ModelFitOptions o;
  o.fusion.calibration.num_frames = 40;  // fewer than fuse's default: a fast test
  o.source = "sim.h5";
  const ModelFit fit = fit_hand_model(ss.session, model, o, "sim");
  ASSERT_TRUE(fit.calibration.ran);
  EXPECT_EQ(fit.model.name(), model.name() + "-S1");
  EXPECT_NE(fit.toml.find("# Written by fingertrack model fit"), std::string::npos);
  // What loads back is the calibrated geometry (bones, markers, mountings).
  const HandGeometry g = HandGeometry::from_model(fit.model);
  const HandGeometry& c = fit.calibration.geometry;
  for (int b = 0; b < model.num_bones(); ++b) EXPECT_LT((g.offset_P[size_t(b)] - c.offset_P[size_t(b)]).norm(), 1e-12);
  for (int m = 0; m < model.num_markers(); ++m) EXPECT_LT((g.p_BM[size_t(m)] - c.p_BM[size_t(m)]).norm(), 1e-12);
  for (int s = 0; s < model.num_sensors(); ++s)
    EXPECT_LT(g.R_BS[size_t(s)].angularDistance(c.R_BS[size_t(s)]), 1e-9);
  EXPECT_EQ(fit.model.joint_names(), model.joint_names());
  // The fitted hand is the subject's size: its middle finger is shorter than the template's.
  auto chain = [](const hand::HandModel& m, const char* tip) {
    double len = 0;
    for (int b = m.bone_index(tip); m.bones()[size_t(b)].parent > 0; b = m.bones()[size_t(b)].parent)
      len += m.bones()[size_t(b)].offset_P.norm();
    return len;
  };
  const hand::HandModel truth = model.with_shape(ss.shape);
  const double fitted = chain(fit.model, "middle_tip"), tmpl = chain(model, "middle_tip"),
               subject = chain(truth, "middle_tip");
  EXPECT_LT(std::abs(fitted - subject), 0.5 * std::abs(tmpl - subject)) << fitted << " " << tmpl << " " << subject;
  const std::string text = fit.to_text();
  EXPECT_NE(text.find("palm scales: length"), std::string::npos) << text;
  EXPECT_NE(text.find("marker RMS over those frames"), std::string::npos) << text;
}

TEST(ModelFit, RefusesWhatCannotBeFitted) {
  const hand::HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(20.0, "S2", 35);
  ModelFitOptions o;
  o.fusion.calibration.enabled = false;
  EXPECT_THROW(fit_hand_model(ss.session, model, o, "sim"), core::InputError);
  o = {};
  o.name = "bad\"name";
  EXPECT_THROW(fit_hand_model(ss.session, model, o, "sim"), core::InputError);
  // Markers in decimetres: the calibration ends on a bound; refused, naming the units.
  for (float& v : ss.session.markers_p_W) v *= 0.1f;
  o = {};
  o.fusion.calibration.num_frames = 30;
  try {
    fit_hand_model(ss.session, model, o, "sim");
    ADD_FAILURE() << "fitted a hand 10x too small";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("check the units"), std::string::npos) << e.what();
  }
}

// The session without its glove (markers only) and, with `mirror`, through the world's
// mirror x -> -x: the other hand.
io::Session markers_only(io::Session s, bool mirror) {
  s.sensor_names.clear();
  s.imu_q_WS.clear();
  if (mirror)
    for (size_t i = 0; i < s.markers_p_W.size(); i += 3) s.markers_p_W[i] = -s.markers_p_W[i];
  return s;
}

TEST(ModelFit, RefusesATemplateOfTheOtherHand) {
  const hand::HandModel right = testing_util::pavllo_model();
  const hand::HandModel left = hand::mirror_hand_model(right).model;
  const sim::SimulatedSession ss = testing_util::simulate(20.0, "S1", 31);
  ModelFitOptions o;
  o.fusion.calibration.num_frames = 30;
  // The recording of the model's own hand: the template fits, its mirror does not.
  const ModelFit fit = fit_hand_model(markers_only(ss.session, false), right, o, "sim");
  ASSERT_GT(fit.handedness.frames, 5);
  EXPECT_LT(fit.handedness.template_rms_m, HandednessTest::kRefuseRatio * fit.handedness.mirror_rms_m)
      << fit.to_text();
  std::printf("same hand: template %.2f mm, mirror %.2f mm\n", fit.handedness.template_rms_m * 1e3,
              fit.handedness.mirror_rms_m * 1e3);
  // Mirrored: the right-hand template is refused in one line that names the cure; the
  // left-hand model fits.
  const io::Session other = markers_only(ss.session, true);
  try {
    fit_hand_model(other, right, o, "left.tsv");
    ADD_FAILURE() << "fitted a right-hand template to a left hand";
  } catch (const core::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("left.tsv: the markers show a left hand, template 'pavllo2018' is a right hand"),
              std::string::npos) << msg;
    EXPECT_NE(msg.find("model mirror"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  const ModelFit l = fit_hand_model(other, left, o, "left.tsv");
  EXPECT_TRUE(l.calibration.ran);
  EXPECT_FALSE(l.handedness.other_hand());
  std::printf("mirrored: left template %.2f mm, its mirror %.2f mm\n", l.handedness.template_rms_m * 1e3,
              l.handedness.mirror_rms_m * 1e3);
  EXPECT_LT(l.calibration.marker_rms_m, 0.003) << l.to_text();
}

TEST(ModelFit, WarnsWithoutFlatHandFrames) {
  const hand::HandModel model = testing_util::pavllo_model();
  const sim::SimulatedSession ss = testing_util::simulate(30.0, "S1", 31);
  ASSERT_TRUE(ss.session.has_calibration_pose());
  ModelFitOptions o;
  o.fusion.calibration.num_frames = 30;
  auto has_flat_warning = [](const ModelFit& f) {
    for (const std::string& w : f.warnings)
      if (w.find("no flat-hand frame") != std::string::npos) return true;
    return false;
  };
  // With the declared pose: no warning; the pose's frames count as flat.
  const ModelFit with_pose = fit_hand_model(ss.session, model, o, "sim");
  EXPECT_TRUE(with_pose.declared_pose);
  EXPECT_GT(with_pose.flat_hand_frames, 0) << with_pose.to_text();
  EXPECT_FALSE(has_flat_warning(with_pose));
  // Undeclared, but the flat frames are there: still no warning.
  io::Session s = ss.session;
  s.calibration_pose_begin_s = s.calibration_pose_end_s = NAN;
  const ModelFit undeclared = fit_hand_model(s, model, o, "sim");
  EXPECT_GT(undeclared.flat_hand_frames, 0) << undeclared.to_text();
  EXPECT_FALSE(has_flat_warning(undeclared));
  // Frames of the pose and the second around it hidden: no flat hand is left; warned, with
  // what to do.
  const int M = s.num_markers();
  for (int64_t t = 0; t < s.num_frames; ++t)
    if (s.time[size_t(t)] < ss.session.calibration_pose_end_s + 1.0)
      for (int m = 0; m < M; ++m) {
        s.markers_visible[size_t(t * M + m)] = 0;
        for (int k = 0; k < 3; ++k) s.markers_p_W[size_t((t * M + m) * 3 + k)] = NAN;
      }
  const ModelFit none = fit_hand_model(s, model, o, "take.csv");
  std::printf("flat frames: declared %lld of %lld (closest %.1f mm), undeclared %lld, hidden %lld (closest %.1f mm)\n",
              static_cast<long long>(with_pose.flat_hand_frames), static_cast<long long>(with_pose.evaluable_frames),
              with_pose.closest_flat_rms_m * 1e3, static_cast<long long>(undeclared.flat_hand_frames),
              static_cast<long long>(none.flat_hand_frames), none.closest_flat_rms_m * 1e3);
  EXPECT_EQ(none.flat_hand_frames, 0) << none.to_text();
  ASSERT_TRUE(has_flat_warning(none)) << none.to_text();
  bool says = false;
  for (const std::string& w : none.warnings)
    says = says || (w.find("take.csv") != std::string::npos && w.find("--calibration-pose") != std::string::npos);
  EXPECT_TRUE(says);
}

}  // namespace
}  // namespace fingertrack::fusion
