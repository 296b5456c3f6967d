// check_hand_model (listing and plausibility warnings) and render_rest_pose.
#include <gtest/gtest.h>

#include <string>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/model_view.h"
#include "test_support.h"

namespace fingertrack {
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
  const HandModelCheck p = check_hand_model(HandModel::load(config_path("hand/pavllo2018.toml")));
  EXPECT_NE(p.text.find("sensors:"), std::string::npos);
  // The reference's hand.csv geometry is mirrored against its 'left' (Unity's left-handed
  // coordinates): the check says so rather than staying silent.
  EXPECT_TRUE(has(p.warnings, "hand = \"left\" but the geometry is a right hand")) << p.text;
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
  const Image img = render_rest_pose(m, o);
  EXPECT_EQ(img.width(), 600);
  EXPECT_EQ(img.height(), 224);
  // Marker discs (red) and alignment discs (blue) appear in every one of the three panels.
  for (int v = 0; v < 3; ++v) {
    int red = 0, blue = 0;
    for (int y = 24; y < img.height(); ++y)
      for (int x = v * 200; x < (v + 1) * 200; ++x) {
        const Rgb c = img.at(x, y);
        red += c.r == 200 && c.g == 40 && c.b == 40;
        blue += c.r == 30 && c.g == 90 && c.b == 200;
      }
    EXPECT_GT(red, 50) << v;
    EXPECT_GT(blue, 20) << v;
  }
  o.panel_px = 10;
  EXPECT_THROW(render_rest_pose(m, o), InputError);
}

}  // namespace
}  // namespace fingertrack
