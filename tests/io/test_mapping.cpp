// Mapping configs: parsing, applying to markers and glove joints, and the all-at-once
// error listing; the shipped Qualisys config on the real recording.
#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/mapping.h"
#include "fingertrack/io/marker_table.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

MarkerRecording recording(const std::vector<std::string>& names) {
  MarkerRecording r;
  r.names = names;
  r.rate_hz = 10;
  r.source = "rec.tsv";
  r.resize(2);
  for (int m = 0; m < int(names.size()); ++m) r.set(1, m, Eigen::Vector3f(float(m), 0, 0));
  return r;
}

std::string error_of_apply(const MarkerRecording& r, const std::string& toml,
                           const std::vector<std::string>& model) {
  return fingertrack::testing::error_of([&] { apply_marker_mapping(r, parse_mapping(toml, "map.toml"), model); });
}

TEST(Mapping, RenamesReordersAndIgnores) {
  const MarkerRecording r = recording({"LMIF", "elbow", "LTHF", "back_top", "back_left"});
  const RecordingMapping m = parse_mapping(
      "[markers]\nLTHF = \"thumb_tip\"\nLMIF = \"index_tip\"\nignore = [\"elbow\", \"back_*\"]\n", "map.toml");
  EXPECT_TRUE(m.markers.present);
  EXPECT_FALSE(m.glove.present);
  const MarkerRecording out = apply_marker_mapping(r, m, {"thumb_tip", "index_tip"});
  validate_marker_recording(out, "mapped");
  EXPECT_EQ(out.names, (std::vector<std::string>{"thumb_tip", "index_tip"}));
  EXPECT_FLOAT_EQ(out.position(1, 0).x(), 2.0f);  // from LTHF (index 2)
  EXPECT_FLOAT_EQ(out.position(1, 1).x(), 0.0f);  // from LMIF
  EXPECT_FALSE(out.is_visible(0, 0));
  EXPECT_EQ(out.time, r.time);
}

TEST(Mapping, ListsEveryProblemAtOnce) {
  const MarkerRecording r = recording({"a", "b", "extra1", "extra2", "ign"});
  const std::string toml =
      "[markers]\na = \"A\"\nb = \"A\"\ngone = \"C\"\nign = \"D\"\nx = \"nonsense\"\nignore = [\"ign\"]\n";
  const std::string e = error_of_apply(r, toml, {"A", "B", "C", "D"});
  for (const char* part : {"rec.tsv with map.toml", "neither mapped nor ignored (2): extra1, extra2",
                           "missing from the recording (2): gone, x", "not hand-model names (1): nonsense (from x)",
                           "nothing maps to (1): B", "mapped more than once (1): A (from a, b)",
                           "both mapped and ignored (1): ign"})
    EXPECT_NE(e.find(part), std::string::npos) << "missing '" << part << "' in: " << e;
}

TEST(Mapping, IdentityWhenThereIsNoTable) {
  const MarkerRecording r = recording({"b", "a", "extra"});
  const MarkerRecording out = apply_marker_mapping(r, parse_mapping("", "empty.toml"), {"a", "b"});
  EXPECT_EQ(out.names, (std::vector<std::string>{"a", "b"}));
  EXPECT_FLOAT_EQ(out.position(1, 0).x(), 1.0f);
  const std::string e = error_of_apply(r, "", {"a", "z"});
  EXPECT_NE(e.find("identity mapping"), std::string::npos) << e;
  EXPECT_NE(e.find("hand-model markers the recording lacks (1): z"), std::string::npos) << e;
  EXPECT_NE(e.find("--map MAP.toml"), std::string::npos) << e;
}

TEST(Mapping, ConfigErrorsNameFileAndLine) {
  auto err = [](const std::string& t) { return fingertrack::testing::error_of([&] { parse_mapping(t, "m.toml"); }); };
  EXPECT_NE(err("[markers]\na = 3\n").find("m.toml:2: [markers] a must be a model name"), std::string::npos);
  EXPECT_NE(err("[markers]\nignore = \"x\"\n").find("m.toml:2: [markers] ignore must be an array"),
            std::string::npos);
  EXPECT_NE(err("[marker]\na = \"b\"\n").find("unknown key 'marker'"), std::string::npos);
  EXPECT_NE(err("[markers]\na = \"b\"\na = \"c\"\n").find("m.toml:3"), std::string::npos);
  EXPECT_NE(err("[markers\n").find("m.toml:1"), std::string::npos);
  EXPECT_THROW(read_mapping("/nonexistent/map.toml"), core::InputError);
}

TEST(Mapping, GlobPatterns) {
  EXPECT_TRUE(glob_match("back_*", "back_left"));
  EXPECT_TRUE(glob_match("back_*", "back_"));
  EXPECT_FALSE(glob_match("back_*", "backleft"));
  EXPECT_TRUE(glob_match("*_tip", "thumb_tip"));
  EXPECT_TRUE(glob_match("*a*b*", "xxaxxbxx"));
  EXPECT_FALSE(glob_match("*a*b", "xxaxxbxx"));
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_FALSE(glob_match("a", "ab"));
}

TEST(Mapping, ShippedQualisysConfigOnTheRealRecording) {
  const MarkerRecording rec = read_qualisys_tsv(testing::shared_data("qualisys-glove/recording.tsv"));
  const RecordingMapping m = read_mapping(testing::config_path("map/qualisys-glove13.toml"));
  const std::vector<std::string> model = {"hand_top",   "hand_left",    "hand_right",  "thumb_tip",
                                          "thumb_middle", "index_tip",  "index_middle", "middle_tip",
                                          "middle_middle", "ring_tip",  "ring_middle", "little_tip",
                                          "little_middle"};
  const MarkerRecording out = apply_marker_mapping(rec, m, model);
  validate_marker_recording(out, "mapped");
  ASSERT_EQ(out.num_markers(), 13);
  EXPECT_EQ(out.num_frames(), 6000);
  for (int k = 0; k < 13; ++k) {
    const int src = rec.marker_index(model[size_t(k)]);
    ASSERT_GE(src, 0);
    for (int64_t t : {int64_t(0), int64_t(885), int64_t(5999)}) {
      ASSERT_EQ(out.is_visible(t, k), rec.is_visible(t, src));
      if (rec.is_visible(t, src)) {
        EXPECT_EQ(out.position(t, k), rec.position(t, src));
      }
    }
  }
  // A model with a marker the recording lacks is reported by name.
  std::vector<std::string> more = model;
  more.push_back("wrist");
  try {
    apply_marker_mapping(rec, m, more);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nothing maps to (1): wrist"), std::string::npos) << e.what();
  }
}

TEST(Mapping, GloveJointsToSensorOrientations) {
  const std::string bvh =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "JOINT LeftHand\n{\nOFFSET 1 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "JOINT LeftHandIndex1\n{\nOFFSET 1 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "End Site\n{\nOFFSET 1 0 0\n}\n}\n}\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n"
      "0 0 0 0 0 0 0 0 0\n90 0 0 0 30 0 0 0 45\n";
  const GloveRecording g = bvh_from_string(bvh, "glove.bvh");
  const RecordingMapping m = parse_mapping(
      "[glove]\nLeftHand = \"hand\"\nLeftHandIndex1 = \"index1\"\nignore = [\"Hips\"]\n", "g.toml");
  const std::vector<float> q = glove_sensor_orientations(g, m, {"index1", "hand"});
  ASSERT_EQ(q.size(), 2u * 2u * 4u);
  const Eigen::Quaterniond hips(Eigen::AngleAxisd(core::kPi / 2, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond hand = hips * Eigen::Quaterniond(Eigen::AngleAxisd(core::kPi / 6, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond index = hand * Eigen::Quaterniond(Eigen::AngleAxisd(core::kPi / 4, Eigen::Vector3d::UnitY()));
  auto at = [&](int t, int s) {
    const float* p = &q[size_t((t * 2 + s) * 4)];
    return Eigen::Quaterniond(p[0], p[1], p[2], p[3]);
  };
  EXPECT_LT(at(0, 0).angularDistance(Eigen::Quaterniond::Identity()), 1e-6);
  EXPECT_LT(at(1, 0).angularDistance(index), 1e-6);
  EXPECT_LT(at(1, 1).angularDistance(hand), 1e-6);
  try {
    glove_sensor_orientations(g, parse_mapping("[glove]\nLeftHand = \"hand\"\n", "g.toml"), {"hand"});
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("glove joints neither mapped nor ignored (2): Hips, LeftHandIndex1"),
              std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fingertrack::io
