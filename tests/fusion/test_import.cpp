#include "fingertrack/fusion/import.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/fusion/fuse.h"
#include "sim_util.h"
#include "synth_util.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

io::MarkerRecording to_recording(const hand::HandModel& model, const FusionInput& in, double rate) {
  io::MarkerRecording r;
  r.names = model.marker_names();
  r.rate_hz = rate;
  r.resize(in.num_frames);
  for (int64_t t = 0; t < in.num_frames; ++t)
    for (int m = 0; m < in.num_markers; ++m) {
      const double* p = in.markers(t) + 3 * m;
      r.set(t, m, Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2])));
    }
  r.source = "rec.c3d";
  return r;
}

// Every sensor a root joint whose local rotation is its world orientation.
io::GloveRecording to_glove(const hand::HandModel& model, const FusionInput& in, double rate) {
  io::GloveRecording g;
  for (const std::string& n : model.sensor_names()) {
    io::GloveJoint j;
    j.name = n;
    j.channels = {io::BvhChannel::kZrotation, io::BvhChannel::kXrotation, io::BvhChannel::kYrotation};
    g.joints.push_back(j);
  }
  g.frame_time_s = 1.0 / rate;
  g.resize(in.num_frames);
  const int S = model.num_sensors();
  for (int64_t t = 0; t < in.num_frames; ++t)
    for (int s = 0; s < S; ++s) {
      Eigen::Quaterniond q = core::quat_from_wxyz(in.glove(t) + 4 * s);
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      core::quat_to_wxyz(q, &g.q_PJ[size_t((t * S + s) * 4)]);
    }
  g.source = "rec.bvh";
  return g;
}

struct Recorded {
  io::MarkerRecording markers;
  io::GloveRecording glove;
};

// Markers at 100 Hz for 12 s; the glove at 60 Hz for 10 s, its clock started `offset`
// after the markers' (t_marker = t_glove + offset).
Recorded record(const hand::HandModel& model, double offset) {
  const HandGeometry g = HandGeometry::from_model(model);
  const auto m = testing_util::make_synthetic(model, g, 1200, 100.0, 0.0, 0.0003, 1, 0.0);
  const auto gl = testing_util::make_synthetic(model, g, 600, 60.0, 0.0, 0.0, 2, offset);
  return {to_recording(model, m.input, 100.0), to_glove(model, gl.input, 60.0)};
}

io::RecordingMapping identity_mapping() { return io::parse_mapping("", "map.toml"); }

TEST(Import, EstimatesTheOffsetAndResamplesBothStreams) {
  const hand::HandModel model = testing_util::pavllo_model();
  const Recorded r = record(model, 0.8);
  ImportOptions o;
  o.fps = 60.0;
  const ImportResult res = import_recordings(r.markers, &r.glove, identity_mapping(), model, o);
  ASSERT_TRUE(res.offset_estimated);
  EXPECT_NEAR(res.offset_used_s, 0.8, 0.008) << res.offset.message;  // half a glove frame
  const io::Session& s = res.session;
  EXPECT_EQ(s.fps, 60.0);
  EXPECT_EQ(s.source, io::SessionSource::kRecorded);
  EXPECT_EQ(s.marker_names, model.marker_names());
  EXPECT_EQ(s.sensor_names, model.sensor_names());
  // Overlap: glove 0.8 .. 10.78 s on the marker clock, markers 0 .. 11.99 s.
  EXPECT_NEAR(double(s.num_frames) / 60.0, 9.98, 0.05);
  EXPECT_DOUBLE_EQ(s.time[0], 0.0);
  // The fused pose of a resampled session matches the motion: the glove of frame t is the
  // hand at marker time 0.8 + t / 60, which the markers show at the same frame.
  FusionOptions fo;
  fo.compare = false;
  io::Session fused = s;
  const FusionSummary sum = fuse_session(&fused, model, fo, "import");
  EXPECT_LT(sum.glove_rms_deg, 1.0);
  EXPECT_LT(sum.marker_rms_mm, 1.0);
}

// The glove offset is estimated once per take: fusing an import with its ImportResult takes
// the import's offset instead of searching the aligned session again, to the same fusion.
TEST(Import, TheImportsOffsetIsTheTakesOffset) {
  const hand::HandModel model = testing_util::pavllo_model();
  const Recorded r = record(model, 0.8);
  ImportOptions o;
  o.fps = 60.0;
  const ImportResult res = import_recordings(r.markers, &r.glove, identity_mapping(), model, o);
  ASSERT_TRUE(res.offset_estimated);
  FusionOptions fo;
  fo.compare = false;
  io::Session searched = res.session, once = res.session;
  const FusionSummary a = fuse_session(&searched, model, fo, "import");
  const FusionSummary b = fuse_session(&once, model, fo, "import", {}, &res);
  // Searched again, the aligned session holds no offset worth applying...
  EXPECT_TRUE(a.offset_estimated);
  EXPECT_FALSE(a.offset_applied) << a.offset.offset_s;
  // ... and passed on, the import's estimate is the one reported.
  EXPECT_TRUE(b.offset_estimated && b.offset_applied);
  EXPECT_DOUBLE_EQ(b.offset.offset_s, res.offset.offset_s);
  ASSERT_EQ(searched.fused_angles.size(), once.fused_angles.size());
  EXPECT_EQ(0, std::memcmp(searched.fused_angles.data(), once.fused_angles.data(),
                           once.fused_angles.size() * sizeof(float)));
  EXPECT_EQ(searched.fused_valid, once.fused_valid);
}

TEST(Import, GivenOffsetIsUsedAndMarkersOnlyWorks) {
  const hand::HandModel model = testing_util::pavllo_model();
  const Recorded r = record(model, 0.5);
  ImportOptions o;
  o.offset_s = 0.5;
  const ImportResult res = import_recordings(r.markers, &r.glove, identity_mapping(), model, o);
  EXPECT_FALSE(res.offset_estimated);
  EXPECT_EQ(res.session.fps, 100.0);  // the marker rate by default
  const ImportResult mo = import_recordings(r.markers, nullptr, identity_mapping(), model, ImportOptions{});
  EXPECT_EQ(mo.session.num_sensors(), 0);
  EXPECT_EQ(mo.session.num_frames, 1200);
}

TEST(Import, CalibrationPoseIsShiftedOntoTheSessionClock) {
  const hand::HandModel model = testing_util::pavllo_model();
  const Recorded r = record(model, 0.8);  // the session starts at 0.8 s on the marker clock
  ImportOptions o;
  o.offset_s = 0.8;
  o.calibration_pose_begin_s = 1.3;
  o.calibration_pose_end_s = 2.8;
  const io::Session s = import_recordings(r.markers, &r.glove, identity_mapping(), model, o).session;
  ASSERT_TRUE(s.has_calibration_pose());
  EXPECT_NEAR(s.calibration_pose_begin_s, 0.5, 1e-9);
  EXPECT_NEAR(s.calibration_pose_end_s, 2.0, 1e-9);
  o.calibration_pose_begin_s = 20.0;
  o.calibration_pose_end_s = 21.0;
  try {
    import_recordings(r.markers, &r.glove, identity_mapping(), model, o);
    ADD_FAILURE() << "a pose outside the recording was accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lies outside the imported time span"), std::string::npos) << e.what();
  }
  o.calibration_pose_end_s = NAN;
  EXPECT_THROW(o.validate(), core::InputError);
}

TEST(Import, StreamsThatDoNotOverlapAreRefused) {
  const hand::HandModel model = testing_util::pavllo_model();
  const Recorded r = record(model, 0.0);
  ImportOptions o;
  o.offset_s = 30.0;
  try {
    import_recordings(r.markers, &r.glove, identity_mapping(), model, o);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not overlap"), std::string::npos) << e.what();
  }
}

TEST(Import, UnmappedModelMarkerAndNonFiniteDataAreRefused) {
  const hand::HandModel model = testing_util::pavllo_model();
  Recorded r = record(model, 0.0);
  const io::RecordingMapping bad =
      io::parse_mapping("[markers]\nLEHAR = \"LEHAR\"\nLEHAL = \"LEHAL\"\n", "map.toml");
  try {
    import_recordings(r.markers, nullptr, bad, model, ImportOptions{});
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("WHARHAR"), std::string::npos) << e.what();
  }
  r.markers.p[30] = INFINITY;  // visible but not finite
  EXPECT_THROW(import_recordings(r.markers, nullptr, identity_mapping(), model, ImportOptions{}), core::InputError);
  Recorded r2 = record(model, 0.0);
  r2.glove.q_PJ[40] = NAN;
  EXPECT_THROW(import_recordings(r2.markers, &r2.glove, identity_mapping(), model, ImportOptions{}), core::InputError);
}

TEST(Import, ReadMarkerFileRejectsUnknownTypes) {
  try {
    io::read_marker_file("take.xyz");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(".xyz"), std::string::npos);
  }
}

TEST(Import, FilesWithDashHeadersAndNoMappingWhenNamesMatch) {
  // A CSV in mm with 'Name-X' headers and a frame column only: the options say the units and
  // the rate; the names are the model's, so no mapping file is needed.
  testing::TempDir dir;
  const hand::HandModel model = testing_util::pavllo_model();
  const Recorded r = record(model, 0.0);
  std::string header = "Frame";
  for (const std::string& n : model.marker_names())
    for (const char* a : {"-X", "-Y", "-Z"}) header += "," + n + a;
  std::string text = header + "\n";
  for (int64_t t = 0; t < 50; ++t) {
    text += std::to_string(t + 1);
    for (int m = 0; m < model.num_markers(); ++m)
      for (int k = 0; k < 3; ++k) text += "," + std::to_string(1000.0 * r.markers.position(t, m)[k]);
    text += "\n";
  }
  core::write_text_file_atomic(dir.file("take.csv"), text);
  RecordingFiles files;
  files.markers = dir.file("take.csv");
  ImportOptions o;
  o.marker_file.units = "mm";
  o.marker_file.rate_hz = 100;
  const ImportResult res = import_files(files, model, o);
  EXPECT_EQ(res.session.num_frames, 50);
  EXPECT_EQ(res.session.session, "take");
  EXPECT_NEAR(res.session.markers_p_W[3 * 4 + 1], r.markers.position(0, 4).y(), 1e-6);
  EXPECT_NE(res.to_text().find("imported take: 50 frames at 100.0 Hz"), std::string::npos) << res.to_text();
  // A name the model lacks (and no mapping): one line naming it and the way out.
  std::string renamed = text;
  const std::string first = model.marker_names()[0];
  for (size_t p = renamed.find(first + "-"); p != std::string::npos && p < header.size(); p = renamed.find(first + "-", p + 1))
    renamed.replace(p, first.size(), "Marker1");
  core::write_text_file_atomic(dir.file("other.csv"), renamed);
  files.markers = dir.file("other.csv");
  try {
    import_files(files, model, o);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("hand-model markers the recording lacks (1): " + first), std::string::npos) << m;
    EXPECT_NE(m.find("--map MAP.toml"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
  // A mapping file renames it.
  core::write_text_file_atomic(dir.file("map.toml"), "[markers]\nMarker1 = \"" + first + "\"\n");
  files.mapping = dir.file("map.toml");
  EXPECT_THROW(import_files(files, model, o), core::InputError);  // the other names are not listed
  std::string map = "[markers]\nMarker1 = \"" + first + "\"\n";
  for (size_t m = 1; m < model.marker_names().size(); ++m)
    map += model.marker_names()[m] + " = \"" + model.marker_names()[m] + "\"\n";
  core::write_text_file_atomic(dir.file("map.toml"), map);
  EXPECT_EQ(import_files(files, model, o).session.num_frames, 50);
}

TEST(Import, TimeIntervals) {
  double a = 0, b = 0;
  parse_time_interval("0.5:2", "--x", &a, &b);
  EXPECT_EQ(a, 0.5);
  EXPECT_EQ(b, 2.0);
  for (const char* bad : {"2:1", "1", "a:2", "1:2x", "0:inf", "1:2:3", ""}) EXPECT_THROW(parse_time_interval(bad, "--x", &a, &b), core::InputError) << bad;
}

}  // namespace
}  // namespace fingertrack::fusion
