// fit_hand_model: the session's calibration saved as a hand model TOML that loads back to
// the calibrated geometry, closer to the subject than the template; refusals.
#include "fingertrack/fusion/model_fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/fusion/geometry.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

TEST(ModelFit, WritesTheCalibratedGeometryAsAModelThatLoadsBack) {
  const HandModel model = testing_util::pavllo_model();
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
  auto chain = [](const HandModel& m, const char* tip) {
    double len = 0;
    for (int b = m.bone_index(tip); m.bones()[size_t(b)].parent > 0; b = m.bones()[size_t(b)].parent)
      len += m.bones()[size_t(b)].offset_P.norm();
    return len;
  };
  const HandModel truth = model.with_shape(ss.shape);
  const double fitted = chain(fit.model, "middle_tip"), tmpl = chain(model, "middle_tip"),
               subject = chain(truth, "middle_tip");
  EXPECT_LT(std::abs(fitted - subject), 0.5 * std::abs(tmpl - subject)) << fitted << " " << tmpl << " " << subject;
  const std::string text = fit.to_text();
  EXPECT_NE(text.find("palm scales: length"), std::string::npos) << text;
  EXPECT_NE(text.find("marker RMS over those frames"), std::string::npos) << text;
}

TEST(ModelFit, RefusesWhatCannotBeFitted) {
  const HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(20.0, "S2", 35);
  ModelFitOptions o;
  o.fusion.calibration.enabled = false;
  EXPECT_THROW(fit_hand_model(ss.session, model, o, "sim"), InputError);
  o = {};
  o.name = "bad\"name";
  EXPECT_THROW(fit_hand_model(ss.session, model, o, "sim"), InputError);
  // Markers in decimetres: the calibration ends on a bound; refused, naming the units.
  for (float& v : ss.session.markers_p_W) v *= 0.1f;
  o = {};
  o.fusion.calibration.num_frames = 30;
  try {
    fit_hand_model(ss.session, model, o, "sim");
    ADD_FAILURE() << "fitted a hand 10x too small";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("check the units"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fingertrack::fusion
