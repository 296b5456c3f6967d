// check_hand_model (listing and plausibility warnings) and render_rest_pose.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/model_view.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using testing::config_path;

const char* kTwoFingerModel = R"(
[model]
name = "tiny"
hand = "right"
[[bone]]
name = "hand"
[[bone]]
name = "index1"
parent = "hand"
finger = "index"
offset = [0.0, -0.09, 0.02]
rest_euler_deg = [90, 0, 0]
dofs = ["x", "y"]
limits_deg = [[-20, 20], [-10, 90]]
radius = 0.008
[[bone]]
name = "index_tip"
parent = "index1"
offset = [0.0, 0.0, 0.05]
radius = 0.007
[[bone]]
name = "thumb1"
parent = "hand"
finger = "thumb"
offset = [0.0, -0.03, 0.03]
dofs = ["x"]
limits_deg = [[0, 50]]
[[marker]]
name = "A"
bone = "hand"
position = [-0.02, -0.05, 0.0]
alignment = true
[[marker]]
name = "B"
bone = "hand"
position = [-0.02, -0.06, 0.0]
alignment = true
[[marker]]
name = "C"
bone = "hand"
position = [-0.02, -0.0602, 0.002]
alignment = true
[[marker]]
name = "TIP"
bone = "index_tip"
position = [0.0, 0.0, 0.0]
)";

bool has(const std::vector<std::string>& w, const std::string& what) {
  for (const std::string& s : w)
    if (s.find(what) != std::string::npos) return true;
  return false;
}

TEST(CheckHandModel, ShippedModelsListEverythingAndPass) {
  const HandModel m = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  const HandModelCheck c = check_hand_model(m);
  EXPECT_TRUE(c.warnings.empty()) << c.text;
  EXPECT_NE(c.text.find("26 DoFs, 13 markers (3 alignment)"), std::string::npos) << c.text;
  EXPECT_NE(c.text.find("y [0, 110]"), std::string::npos) << c.text;  // a PIP flexion limit
  for (const std::string& n : m.marker_names()) EXPECT_NE(c.text.find(n), std::string::npos) << n;
  EXPECT_NE(c.text.find("checks: ok"), std::string::npos);
  // hand.csv's left glove read in right-handed coordinates is a right hand, and the model says
  // so; its mirror is the left hand. No shipped model gets a warning.
  for (const char* name : {"hand/pavllo2018.toml", "hand/pavllo2018-left.toml"}) {
    const HandModelCheck p = check_hand_model(HandModel::load(config_path(name)));
    EXPECT_NE(p.text.find("sensors:"), std::string::npos) << name;
    EXPECT_TRUE(p.warnings.empty()) << name << "\n" << p.text;
  }
}

TEST(CheckHandModel, TheHandednessWarningFiresOnAMislabelledModel) {
  // The left hand's geometry labelled "right" (what reading Unity's numbers right-handed gave).
  std::string text = core::read_text_file(config_path("hand/pavllo2018-left.toml"));
  const size_t at = text.find("hand = \"left\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 13, "hand = \"right\"");
  const HandModelCheck c = check_hand_model(HandModel::parse(text, "mislabelled.toml"));
  EXPECT_TRUE(has(c.warnings, "hand = \"right\" but the geometry is a left hand")) << c.text;
  EXPECT_TRUE(has(c.warnings, "model mirror")) << c.text;
}

TEST(CheckHandModel, CapsuleWarningsSayWhatToDo) {
  // A fitted model whose index_middle marker (on index1) ended 6 mm from the proximal
  // phalanx's axis, inside its capsule (index2's radius, 8.5 mm).
  std::string text = core::read_text_file(config_path("hand/qualisys-glove13.toml"));
  const HandModel m = HandModel::parse(text, "q.toml");
  const int mk = m.marker_index("index_middle");
  ASSERT_GE(mk, 0);
  const size_t at = text.find("name = \"index_middle\"");
  ASSERT_NE(at, std::string::npos);
  const size_t pos = text.find("position", at);
  const size_t end = text.find('\n', pos);
  const std::string bone = m.bones()[size_t(m.markers()[size_t(mk)].bone)].name;
  // Move the marker onto the segment towards the child joint, 6 mm dorsal of its axis.
  int child = -1;
  for (int b = 0; b < m.num_bones(); ++b)
    if (m.bones()[size_t(b)].parent == m.markers()[size_t(mk)].bone) child = b;
  ASSERT_GE(child, 0);
  const Eigen::Vector3d mid = 0.5 * m.bones()[size_t(child)].offset_P;
  char buf[160];
  std::snprintf(buf, sizeof buf, "position = [%.6f, %.6f, %.6f]", mid.x() - 0.006, mid.y(), mid.z());
  text.replace(pos, end - pos, buf);
  const HandModelCheck c = check_hand_model(HandModel::parse(text, "fitted.toml"));
  EXPECT_TRUE(has(c.warnings, "marker index_middle lies inside the capsule of " + m.bones()[size_t(child)].name)) << c.text;
  EXPECT_TRUE(has(c.warnings, "set radius = 0.0055 in [[bone]] " + m.bones()[size_t(child)].name)) << c.text;
  // On the axis itself: the fit or the mapping is wrong, not the radius.
  std::snprintf(buf, sizeof buf, "position = [%.6f, %.6f, %.6f]", mid.x(), mid.y(), mid.z());
  const size_t pos2 = text.find("position", at), end2 = text.find('\n', pos2);
  text.replace(pos2, end2 - pos2, buf);
  const HandModelCheck a = check_hand_model(HandModel::parse(text, "fitted.toml"));
  EXPECT_TRUE(has(a.warnings, "sits on the bone's axis: check that it is on bone " + bone)) << a.text;
  EXPECT_TRUE(has(a.warnings, "--calibration-pose")) << a.text;
}

TEST(CheckHandModel, WarnsAboutWhatLoadsButCannotTrack) {
  const HandModelCheck c = check_hand_model(HandModel::parse(kTwoFingerModel, "tiny.toml"));
  EXPECT_TRUE(has(c.warnings, "markers B and C are 2.0 mm apart")) << c.text;
  EXPECT_TRUE(has(c.warnings, "collinear")) << c.text;
  EXPECT_TRUE(has(c.warnings, "no marker on or below bone thumb1")) << c.text;
  EXPECT_TRUE(has(c.warnings, "marker TIP lies inside the capsule of index_tip")) << c.text;
  EXPECT_FALSE(has(c.warnings, "bone index1")) << c.text;  // TIP is below it
  EXPECT_NE(c.text.find("warnings:"), std::string::npos);
}

TEST(RenderRestPose, DrawsThreeViewsWithMarkers) {
  const HandModel m = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  RestPoseViewOptions o;
  o.panel_px = 200;
  const core::Image img = render_rest_pose(m, o);
  EXPECT_EQ(img.width(), 600);
  EXPECT_EQ(img.height(), 224);
  // Marker discs (red) and alignment discs (blue) appear in every one of the three panels.
  for (int v = 0; v < 3; ++v) {
    int red = 0, blue = 0;
    for (int y = 24; y < img.height(); ++y)
      for (int x = v * 200; x < (v + 1) * 200; ++x) {
        const core::Rgb c = img.at(x, y);
        red += c.r == 200 && c.g == 40 && c.b == 40;
        blue += c.r == 30 && c.g == 90 && c.b == 200;
      }
    EXPECT_GT(red, 50) << v;
    EXPECT_GT(blue, 20) << v;
  }
  o.panel_px = 10;
  EXPECT_THROW(render_rest_pose(m, o), core::InputError);
}

}  // namespace
}  // namespace fingertrack::hand
