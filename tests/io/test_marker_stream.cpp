// read_marker_stream: a marker file in a model's marker order (by name or by a mapping
// config), a time range of it, and the refusals naming the file.
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/marker_stream.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

using testing::error_of;
using testing::TempDir;

// Markers b, a, extra over 4 frames at 10 Hz; marker b hidden in frame 1. Coordinates in
// metres: x = marker index + 1, y = frame, z = 0.
const char* kCsv =
    "time,b.x,b.y,b.z,a.x,a.y,a.z,extra.x,extra.y,extra.z\n"
    "0.0,1,0,0,2,0,0,3,0,0\n"
    "0.1,,,,2,1,0,3,1,0\n"
    "0.2,1,2,0,2,2,0,3,2,0\n"
    "0.3,1,3,0,2,3,0,3,3,0\n";

TEST(MarkerStream, OrdersByNameAndLeavesOutWhatTheModelLacks) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("r.csv"), kCsv);
  const MarkerRecording r = read_marker_stream(dir.file("r.csv"), {"a", "b"});
  EXPECT_EQ(r.names, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(r.num_frames(), 4);
  EXPECT_FLOAT_EQ(r.position(2, 0).x(), 2.0f);  // a
  EXPECT_FLOAT_EQ(r.position(2, 1).x(), 1.0f);  // b
  EXPECT_FALSE(r.is_visible(1, 1));
  EXPECT_TRUE(std::isnan(r.position(1, 1).y()));
  EXPECT_TRUE(r.is_visible(1, 0));
  EXPECT_EQ(r.source, dir.file("r.csv"));
  validate_marker_recording(r, "stream");
}

TEST(MarkerStream, MappingConfigRenamesAndRangeKeepsFrames) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("r.csv"), kCsv);
  core::write_text_file_atomic(dir.file("map.toml"), "[markers]\nextra = \"tip\"\nb = \"base\"\nignore = [\"a\"]\n");
  MarkerStreamOptions o;
  o.mapping = dir.file("map.toml");
  o.start_s = 0.1;
  o.end_s = 0.3;  // frames 1 and 2
  const MarkerRecording r = read_marker_stream(dir.file("r.csv"), {"tip", "base"}, o);
  EXPECT_EQ(r.names, (std::vector<std::string>{"tip", "base"}));
  ASSERT_EQ(r.num_frames(), 2);
  EXPECT_DOUBLE_EQ(r.time[0], 0.1);  // the file's clock, not shifted
  EXPECT_FLOAT_EQ(r.position(0, 0).x(), 3.0f);
  EXPECT_FLOAT_EQ(r.position(1, 0).y(), 2.0f);
  EXPECT_FALSE(r.is_visible(0, 1));
  // A mapping that leaves a file marker unaccounted for lists it, naming file and config.
  core::write_text_file_atomic(dir.file("bad.toml"), "[markers]\nextra = \"tip\"\nb = \"base\"\n");
  o.mapping = dir.file("bad.toml");
  const std::string e = error_of([&] { read_marker_stream(dir.file("r.csv"), {"tip", "base"}, o); });
  EXPECT_NE(e.find(dir.file("r.csv") + " with " + dir.file("bad.toml")), std::string::npos) << e;
  EXPECT_NE(e.find("neither mapped nor ignored (1): a"), std::string::npos) << e;
}

TEST(MarkerStream, RangeOutsideTheRecordingNamesItsFields) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("r.csv"), kCsv);
  MarkerStreamOptions o;
  o.start_s = 5.0;
  o.range_name = "'takes[0].start_s' / end_s";
  const std::string e = error_of([&] { read_marker_stream(dir.file("r.csv"), {"a"}, o); });
  EXPECT_NE(e.find(dir.file("r.csv") + ": 'takes[0].start_s' / end_s: 5 to inf s holds 0 frames"), std::string::npos)
      << e;
  // An end past the recording's last frame: the piece it holds, said (a 120 Hz file read
  // with a recipe written for 100 Hz ends early); an end within a frame of it is silent.
  o.start_s = 0.1;
  o.end_s = 0.9;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(read_marker_stream(dir.file("r.csv"), {"a"}, o).num_frames(), 3);
  std::string w = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(w.find("warning: " + dir.file("r.csv") + ": 'takes[0].start_s' / end_s: end_s = 0.9 s is past the end of " +
                   dir.file("r.csv") + " (its last frame is at 0.3 s): the piece holds 0.1 to 0.3 s"),
            std::string::npos)
      << w;
  o.end_s = 0.4;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(read_marker_stream(dir.file("r.csv"), {"a"}, o).num_frames(), 3);
  w = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(w.find("past the end"), std::string::npos) << w;
  o.start_s = 0.2;
  o.end_s = 0.1;
  EXPECT_NE(error_of([&] { read_marker_stream(dir.file("r.csv"), {"a"}, o); }).find("expected start_s < end_s"),
            std::string::npos);
}

TEST(MarkerStream, AMissingMarkerIsRefusedOrReportedAsNeverVisible) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("r.csv"), kCsv);
  const std::string e = error_of([&] { read_marker_stream(dir.file("r.csv"), {"a", "z"}); });
  EXPECT_EQ(e.rfind(dir.file("r.csv"), 0), 0u) << e;
  EXPECT_NE(e.find("hand-model markers the recording lacks (1): z"), std::string::npos) << e;
  EXPECT_NE(e.find("--map MAP.toml"), std::string::npos) << e;
  // The caller that words its own refusal gets the names and a column never visible.
  std::vector<std::string> missing = {"stale"};
  const MarkerRecording r = read_marker_stream(dir.file("r.csv"), {"z", "a"}, {}, &missing);
  EXPECT_EQ(missing, (std::vector<std::string>{"z"}));
  for (int64_t t = 0; t < r.num_frames(); ++t) {
    EXPECT_FALSE(r.is_visible(t, 0));
    EXPECT_TRUE(std::isnan(r.position(t, 0).x()));
  }
  EXPECT_FLOAT_EQ(r.position(3, 1).y(), 3.0f);
  validate_marker_recording(r, "stream");
}

TEST(MarkerStream, UnitsApplyToTablesAndAWrongUnitIsRefused) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("r.csv"), kCsv);
  MarkerStreamOptions o;
  o.file.units = "mm";
  const MarkerRecording r = read_marker_stream(dir.file("r.csv"), {"a"}, o);
  EXPECT_NEAR(r.position(3, 0).y(), 0.003, 1e-9);
  o.file.units = "furlong";
  EXPECT_THROW(read_marker_stream(dir.file("r.csv"), {"a"}, o), core::InputError);
  // Qualisys TSV and C3D state their own units: a unit for them names the file.
  core::write_text_file_atomic(dir.file("r.tsv"), "NO_OF_FRAMES\t1\n");
  o.file.units = "mm";
  const std::string e = error_of([&] { read_marker_stream(dir.file("r.tsv"), {"a"}, o); });
  EXPECT_EQ(e.rfind(dir.file("r.tsv"), 0), 0u) << e;
  EXPECT_NE(e.find("--units applies to CSV tables only"), std::string::npos) << e;
}

TEST(MarkerStream, ADamagedFileNamesTheFile) {
  TempDir dir;
  std::string text = kCsv;
  text.replace(text.find("0.2,1,2"), 7, "0.2,1,x");  // a cell that is not a number
  core::write_text_file_atomic(dir.file("bad.csv"), text);
  std::string e = error_of([&] { read_marker_stream(dir.file("bad.csv"), {"a", "b"}); });
  EXPECT_EQ(e.rfind(dir.file("bad.csv"), 0), 0u) << e;
  core::write_text_file_atomic(dir.file("cut.tsv"),
                         "NO_OF_FRAMES\t3\nNO_OF_MARKERS\t1\nFREQUENCY\t100\nMARKER_NAMES\ta\n1\t2\t3\n");
  MarkerStreamOptions strict;
  strict.file.strict = true;  // without it the complete rows are read, with a warning
  e = error_of([&] { read_marker_stream(dir.file("cut.tsv"), {"a"}, strict); });
  EXPECT_EQ(e.rfind(dir.file("cut.tsv"), 0), 0u) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  core::write_text_file_atomic(dir.file("junk.c3d"), "not a c3d file at all");
  e = error_of([&] { read_marker_stream(dir.file("junk.c3d"), {"a"}); });
  EXPECT_EQ(e.rfind(dir.file("junk.c3d"), 0), 0u) << e;
  e = error_of([&] { read_marker_stream(dir.file("none.csv"), {"a"}); });
  EXPECT_NE(e.find(dir.file("none.csv")), std::string::npos) << e;
}

TEST(MarkerStream, SessionMarkersTakeTheSameRoute) {
  Session s;
  s.marker_names = {"b", "a"};
  s.fps = 10;
  s.resize(2);
  s.markers_p_W = {1, 0, 0, 2, 0, 0, 1, 1, 0, 2, 1, 0};
  s.markers_visible = {1, 1, 1, 1};
  std::vector<std::string> missing;
  const MarkerRecording r = marker_stream(session_markers(s, "s.h5"), {"a", "c"}, {}, &missing);
  EXPECT_EQ(missing, (std::vector<std::string>{"c"}));
  EXPECT_EQ(r.source, "s.h5");
  EXPECT_FLOAT_EQ(r.position(1, 0).x(), 2.0f);
  EXPECT_EQ(r.time, s.time);
}

}  // namespace
}  // namespace fingertrack::io
