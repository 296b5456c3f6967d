// Qualisys TSV reader: the real recording in ../shared/data, older layouts, missing-data
// conventions and errors with file:line and column.
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/io/marker_table.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

std::string error_of(const std::string& text, const QualisysTsvOptions& o = {}) {
  return fingertrack::testing::error_of([&] { qualisys_tsv_from_string(text, "test.tsv", o); });
}

const std::string kHeader =
    "NO_OF_FRAMES\t3\r\nNO_OF_CAMERAS\t7\r\nNO_OF_MARKERS\t2\r\nFREQUENCY\t200\r\n"
    "NO_OF_ANALOG\t0\r\nANALOG_FREQUENCY\t0\r\nDESCRIPTION\t--\r\n"
    "TIME_STAMP\t2021-08-26, 15:19:24.317\t1483034.68525310\r\nDATA_INCLUDED\t3D\r\n"
    "MARKER_NAMES\tA\tB\r\n";

TEST(QualisysTsv, RealRecordingImports) {
  const MarkerRecording r = read_qualisys_tsv(testing::shared_data("qualisys-glove/recording.tsv"));
  validate_marker_recording(r, "recording.tsv");
  EXPECT_EQ(r.num_frames(), 6000);
  EXPECT_EQ(r.num_markers(), 21);
  EXPECT_DOUBLE_EQ(r.rate_hz, 100.0);
  const std::vector<std::string> first = {"hand_top", "hand_left", "hand_right", "thumb_tip",
                                          "thumb_middle", "little_tip"};
  for (size_t i = 0; i < first.size(); ++i) EXPECT_EQ(r.names[i], first[i]);
  EXPECT_EQ(r.names[20], "pillow_right");
  // First row: hand_top 110.406 135.075 460.584 mm; pillow_right 371.959 289.915 223.330 mm.
  EXPECT_TRUE(r.is_visible(0, 0));
  EXPECT_NEAR(r.position(0, 0).x(), 0.110406, 1e-7);
  EXPECT_NEAR(r.position(0, 0).y(), 0.135075, 1e-7);
  EXPECT_NEAR(r.position(0, 0).z(), 0.460584, 1e-7);
  EXPECT_NEAR(r.position(0, 20).z(), 0.223330, 1e-7);
  EXPECT_NEAR(r.position(0, 20).x(), 0.371959, 1e-7);
  EXPECT_DOUBLE_EQ(r.time[0], 0.0);
  EXPECT_NEAR(r.time[1], 0.01, 1e-12);
  EXPECT_NEAR(r.time[5999], 59.99, 1e-9);
  // The export writes gaps as "nan" (1839 cells = 613 marker samples: thumb_tip, ring_tip
  // and middle_tip); they come out invisible.
  int64_t missing = 0;
  for (uint8_t v : r.visible) missing += v ? 0 : 1;
  EXPECT_EQ(missing, 613);
  // The first gap: thumb_tip at line 898 of the file (frame index 885).
  EXPECT_TRUE(r.is_visible(884, r.marker_index("thumb_tip")));
  EXPECT_FALSE(r.is_visible(885, r.marker_index("thumb_tip")));
  EXPECT_TRUE(std::isnan(r.position(885, r.marker_index("thumb_tip")).y()));
}

TEST(QualisysTsv, ColumnHeaderWithTrailingTabAndTrajectoryTypes) {
  const std::string text = kHeader + "TRAJECTORY_TYPES\tMeasured\tMixed\r\n"
                           "Frame\tTime\tA X\tA Y\tA Z\tB X\tB Y\tB Z\t\r\n"
                           "1\t0.000\t1\t2\t3\t4\t5\t6\r\n"
                           "2\t0.005\t0.000\t0.000\t0.000\t4\t5\t6\r\n"
                           "3\t0.010\t1\t\t3\tnan\tNaN\tnan\r\n";
  const MarkerRecording r = qualisys_tsv_from_string(text, "test.tsv");
  ASSERT_EQ(r.num_frames(), 3);
  EXPECT_EQ(r.names, (std::vector<std::string>{"A", "B"}));
  EXPECT_NEAR(r.position(0, 1).z(), 0.006, 1e-9);
  EXPECT_FALSE(r.is_visible(1, 0));  // 0, 0, 0: a QTM gap
  EXPECT_TRUE(r.is_visible(1, 1));
  EXPECT_FALSE(r.is_visible(2, 0));  // empty cell
  EXPECT_FALSE(r.is_visible(2, 1));  // nan
  EXPECT_NEAR(r.time[2], 0.010, 1e-12);
  QualisysTsvOptions keep_zero;
  keep_zero.zero_is_missing = false;
  EXPECT_TRUE(qualisys_tsv_from_string(text, "test.tsv", keep_zero).is_visible(1, 0));
}

TEST(QualisysTsv, OlderExportsWithoutColumnHeader) {
  // Coordinates only: time from FREQUENCY.
  const MarkerRecording a =
      qualisys_tsv_from_string(kHeader + "1\t2\t3\t4\t5\t6\n1\t2\t3\t4\t5\t6\n7\t8\t9\t1\t2\t3\n", "old.tsv");
  ASSERT_EQ(a.num_frames(), 3);
  EXPECT_NEAR(a.time[2], 0.01, 1e-12);
  EXPECT_NEAR(a.position(2, 0).x(), 0.007, 1e-9);
  // Frame and Time columns without a header row.
  const MarkerRecording b = qualisys_tsv_from_string(
      kHeader + "1\t0.1\t1\t2\t3\t4\t5\t6\n2\t0.2\t1\t2\t3\t4\t5\t6\n3\t0.3\t7\t8\t9\t1\t2\t3\n", "old.tsv");
  EXPECT_NEAR(b.time[0], 0.1, 1e-12);
  EXPECT_NEAR(b.position(2, 1).z(), 0.003, 1e-9);
  EXPECT_NE(error_of(kHeader + "1\t2\t3\t4\t5\n").find("test.tsv:11: first data row has 5 fields"),
            std::string::npos);
}

TEST(QualisysTsv, OptionsOverrideRateAndUnits) {
  QualisysTsvOptions o;
  o.rate_hz = 50;
  o.units = "m";
  const MarkerRecording r =
      qualisys_tsv_from_string(kHeader + "1\t2\t3\t4\t5\t6\n1\t2\t3\t4\t5\t6\n1\t2\t3\t4\t5\t6\n", "o.tsv", o);
  EXPECT_DOUBLE_EQ(r.rate_hz, 50.0);
  EXPECT_NEAR(r.position(0, 0).x(), 1.0, 1e-9);
  o.units = "furlong";
  EXPECT_NE(error_of(kHeader, o).find("units is 'furlong'"), std::string::npos);
}

TEST(QualisysTsvErrors, TruncatedAndInconsistentFiles) {
  const std::string rows = "Frame\tTime\tA X\tA Y\tA Z\tB X\tB Y\tB Z\n1\t0\t1\t2\t3\t4\t5\t6\n"
                           "2\t0.005\t1\t2\t3\t4\t5\t6\n";
  // A file cut short (fewer rows than NO_OF_FRAMES, a partial last row): its complete rows,
  // with a warning, as C3D; strict refuses it.
  QualisysTsvOptions strict;
  strict.strict = true;
  for (const std::string& cut : {kHeader + rows, kHeader + rows + "3\t0.01\t1\t2\t3\t4\n"}) {
    const MarkerRecording r = qualisys_tsv_from_string(cut, "test.tsv");
    ASSERT_EQ(r.num_frames(), 2);
    EXPECT_NEAR(r.position(1, 1).z(), 0.006, 1e-9);
  }
  std::string e = error_of(kHeader + rows, strict);  // 2 rows, NO_OF_FRAMES 3
  EXPECT_NE(e.find("NO_OF_FRAMES (line 1) is 3 but the file has 2 data rows (truncated?)"),
            std::string::npos) << e;
  e = error_of(kHeader + rows + "3\t0.01\t1\t2\t3\t4\n", strict);  // a cut-off last row
  EXPECT_NE(e.find("test.tsv:14: row has 6 fields; expected 8"), std::string::npos) << e;
  // Only the last row may be partial; more rows than announced are never read.
  e = error_of(kHeader + rows + "3\t0.01\t1\t2\t3\t4\n4\t0.015\t1\t2\t3\t4\t5\t6\n");
  EXPECT_NE(e.find("test.tsv:14: row has 6 fields; expected 8"), std::string::npos) << e;
  e = error_of(kHeader + rows + "3\t0.01\t1\t2\t3\t4\t5\t6\n4\t0.015\t1\t2\t3\t4\t5\t6\n");
  EXPECT_NE(e.find("NO_OF_FRAMES (line 1) is 3 but the file has 4 data rows"), std::string::npos) << e;
  e = error_of(kHeader + rows + "3\t0.01\t1\t2\tx3\t4\t5\t6\n");
  EXPECT_NE(e.find("test.tsv:14: column 5 ('A Z'): 'x3' is not a number"), std::string::npos) << e;
  e = error_of(kHeader + rows + "3\t0.01\t1\t2\t3\tinf\t5\t6\n");
  EXPECT_NE(e.find("test.tsv:14: column 6 ('B X'): 'inf' is not a finite number"), std::string::npos) << e;
  e = error_of(kHeader + rows + "3\t0.001\t1\t2\t3\t4\t5\t6\n");
  EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
  e = error_of(kHeader + "Frame\tTime\tA X\tA Y\tA Z\tC X\tC Y\tC Z\n");
  EXPECT_NE(e.find("test.tsv:11: the column header's markers differ from MARKER_NAMES"), std::string::npos) << e;
  e = error_of(kHeader + "Frame\tTime\tA X\tA Y\tA Z\tB X\tB Y\tB W\n");
  EXPECT_NE(e.find("column 8 ('B W')"), std::string::npos) << e;
}

TEST(QualisysTsvErrors, HeaderProblems) {
  EXPECT_NE(error_of("1\t2\t3\n").find("no Qualisys TSV header"), std::string::npos);
  EXPECT_NE(error_of("NO_OF_FRAMES\t1\nFREQUENCY\t100\n1\t2\t3\n").find("no MARKER_NAMES"),
            std::string::npos);
  std::string h = kHeader;
  h.replace(h.find("FREQUENCY\t200"), 13, "FREQUENCY\tEXT");
  EXPECT_NE(error_of(h).find("test.tsv:4: FREQUENCY is 'EXT'"), std::string::npos);
  h = kHeader;
  h.replace(h.find("NO_OF_MARKERS\t2"), 15, "NO_OF_MARKERS\t3");
  EXPECT_NE(error_of(h).find("NO_OF_MARKERS is 3 but MARKER_NAMES lists 2"), std::string::npos);
  h = kHeader;
  h.replace(h.find("DATA_INCLUDED\t3D"), 16, "DATA_INCLUDED\t2D");
  EXPECT_NE(error_of(h).find("expected 3D"), std::string::npos);
  h = kHeader;
  h.replace(h.find("MARKER_NAMES\tA\tB"), 16, "MARKER_NAMES\tA\tA");
  EXPECT_NE(error_of(h).find("'A' appears twice"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack::io
