// Generic marker CSV: header variants, delimiters, units, missing cells, time / rate, the
// writer's exact round trip and errors with file:line and column.
#include <cmath>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/marker_table.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

std::string error_of(const std::string& text, const CsvReadOptions& o = {}) {
  return fingertrack::testing::error_of([&] { marker_csv_from_string(text, "test.csv", o); });
}

TEST(MarkerCsv, HeaderStylesAndMissingCells) {
  const std::string text =
      "# exported by a script\n"
      "time,LMIF X,LMIF Y,LMIF Z,thumb_tip.x,thumb_tip.y,thumb_tip.z,\"w:x\",\"w:y\",\"w:z\"\n"
      "0.00,1,2,3,4,5,6,7,8,9\n"
      "0.01,,2,3,nan,NaN,nan,7,8,9\n"
      "0.02,1.5,2.5,3.5,4,5,6,null,8,9\n";
  const MarkerRecording r = marker_csv_from_string(text, "a.csv");
  validate_marker_recording(r, "a.csv");
  EXPECT_EQ(r.names, (std::vector<std::string>{"LMIF", "thumb_tip", "w"}));
  ASSERT_EQ(r.num_frames(), 3);
  EXPECT_NEAR(r.rate_hz, 100.0, 1e-9);
  EXPECT_NEAR(r.position(0, 2).z(), 9.0, 1e-6);  // metres by default
  EXPECT_FALSE(r.is_visible(1, 0));
  EXPECT_FALSE(r.is_visible(1, 1));
  EXPECT_TRUE(r.is_visible(1, 2));
  EXPECT_FALSE(r.is_visible(2, 2));
  EXPECT_NEAR(r.position(2, 0).y(), 2.5, 1e-6);
}

TEST(MarkerCsv, DelimitersUnitsAndAxisOrder) {
  // Semicolons detected; underscores; Z before X; millimetres.
  CsvReadOptions o;
  o.units = "mm";
  const MarkerRecording r =
      marker_csv_from_string("Frame;Time;a_z;a_x;a_y\n1;0.5;30;10;20\n2;0.75;31;11;21\n", "s.csv", o);
  EXPECT_NEAR(r.position(1, 0).x(), 0.011, 1e-9);
  EXPECT_NEAR(r.position(1, 0).z(), 0.031, 1e-9);
  EXPECT_NEAR(r.rate_hz, 4.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.time[0], 0.5);
  // Tabs, no time column: the rate comes from the options.
  o.rate_hz = 60;
  o.units = "cm";
  const MarkerRecording t = marker_csv_from_string("b.x\tb.y\tb.z\n1\t2\t3\n4\t5\t6\n", "t.csv", o);
  EXPECT_NEAR(t.time[1], 1.0 / 60, 1e-12);
  EXPECT_NEAR(t.position(1, 0).z(), 0.06, 1e-8);  // float
  // Explicit delimiter and named time column.
  CsvReadOptions e;
  e.delimiter = ',';
  e.time_column = "stamp";
  const MarkerRecording s = marker_csv_from_string("stamp,m X,m Y,m Z\n1,0,0,0\n3,1,1,1\n", "e.csv", e);
  EXPECT_NEAR(s.rate_hz, 0.5, 1e-12);
  EXPECT_TRUE(s.is_visible(0, 0));  // zeros are data unless zero_is_missing
  e.zero_is_missing = true;
  EXPECT_FALSE(marker_csv_from_string("stamp,m X,m Y,m Z\n1,0,0,0\n3,1,1,1\n", "e.csv", e).is_visible(0, 0));
}

TEST(MarkerCsv, UnknownColumns) {
  const std::string text = "time,a.x,a.y,a.z,quality\n0,1,2,3,0.9\n1,1,2,3,0.8\n";
  const std::string e = error_of(text);
  EXPECT_NE(e.find("test.csv:1: column 5 ('quality') is neither"), std::string::npos) << e;
  CsvReadOptions o;
  o.ignore_unknown_columns = true;
  EXPECT_EQ(marker_csv_from_string(text, "u.csv", o).num_markers(), 1);
}

TEST(MarkerCsv, EveryCoordinateColumnForm) {
  // The same two frames under every header form of kCsvColumnForms, both axis cases.
  const char* forms[] = {"%s X", "%s_X", "%s.X", "%s:X", "%s-X", "%s/X", "%s[X]", "%s(X)", "%s (X)",
                         "%s x", "%s_x", "%s.x", "%s:x", "%s-x", "%s/x", "%s[x]", "%s(x)", "%s [ x ]"};
  for (const char* form : forms) {
    std::string header = "time";
    for (const char* name : {"Marker1", "Marker2"})
      for (char axis : {'X', 'Y', 'Z'}) {
        std::string col = form;
        col.replace(col.find("%s"), 2, name);
        const size_t a = col.find_last_of("Xx");
        col[a] = form[std::string(form).find_last_of("Xx")] == 'x' ? char(std::tolower(axis)) : axis;
        header += "," + col;
      }
    const MarkerRecording r =
        marker_csv_from_string(header + "\n0,1,2,3,4,5,6\n0.01,7,8,9,nan,nan,nan\n", "f.csv");
    ASSERT_EQ(r.names, (std::vector<std::string>{"Marker1", "Marker2"})) << header;
    EXPECT_EQ(r.position(0, 1), Eigen::Vector3f(4, 5, 6)) << header;
    EXPECT_EQ(r.position(1, 0), Eigen::Vector3f(7, 8, 9)) << header;
    EXPECT_FALSE(r.is_visible(1, 1)) << header;
  }
  // Names may hold separators themselves; only the last one splits off the axis.
  const MarkerRecording r = marker_csv_from_string("t,R-hand.top-X,R-hand.top-Y,R-hand.top-Z\n0,1,2,3\n1,1,2,3\n", "n.csv");
  EXPECT_EQ(r.names, std::vector<std::string>{"R-hand.top"});
  // Not coordinate columns: no axis letter, an empty name, two letters in brackets.
  for (const char* bad : {"Marker1-W", "-X", "[X]", "Marker1[XY]", "Marker1X"}) {
    const std::string e = error_of(std::string("time,") + bad + "\n0,1\n");
    EXPECT_NE(e.find("is neither a time, frame nor marker coordinate column"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("--ignore-unknown-columns"), std::string::npos) << e;
    EXPECT_NE(e.find("'<marker>-X'"), std::string::npos) << e;
  }
}

TEST(MarkerFile, OptionsReachTheReaders) {
  testing::TempDir dir;
  core::write_text_file_atomic(dir.file("a.csv"), "frame,Marker1-X,Marker1-Y,Marker1-Z,quality\n1,10,20,30,1\n2,11,21,31,1\n");
  MarkerFileOptions o;
  o.units = "mm";
  o.rate_hz = 120;
  EXPECT_THROW(read_marker_file(dir.file("a.csv"), o), core::InputError);  // 'quality'
  o.ignore_unknown_columns = true;
  const MarkerRecording r = read_marker_file(dir.file("a.csv"), o);
  EXPECT_EQ(r.names, std::vector<std::string>{"Marker1"});
  EXPECT_NEAR(r.position(1, 0).y(), 0.021, 1e-7);
  EXPECT_NEAR(r.time[1], 1.0 / 120, 1e-12);
  MarkerFileOptions bad;
  bad.units = "inch";
  EXPECT_THROW(read_marker_file(dir.file("a.csv"), bad), core::InputError);
  bad = {};
  bad.rate_hz = -1;
  EXPECT_THROW(bad.validate(), core::InputError);
  MarkerFileOptions tsv;
  tsv.ignore_unknown_columns = true;
  core::write_text_file_atomic(dir.file("a.tsv"), "NO_OF_FRAMES\t1\n");
  try {
    read_marker_file(dir.file("a.tsv"), tsv);
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("CSV tables only"), std::string::npos) << e.what();
  }
}

TEST(MarkerCsv, WriterRoundTripIsExact) {
  MarkerRecording r;
  r.names = {"LMIF", "LTHF", "hand top"};
  r.rate_hz = 120;
  r.resize(25);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2, 2);
  for (int t = 0; t < 25; ++t)
    for (int m = 0; m < 3; ++m)
      if ((t + m) % 7) r.set(t, m, Eigen::Vector3f(u(rng), u(rng), u(rng)));
  for (char d : {',', ';', '\t'}) {
    CsvWriteOptions wo;
    wo.delimiter = d;
    const MarkerRecording back = marker_csv_from_string(marker_csv_to_string(r, wo), "rt.csv");
    ASSERT_EQ(back.names, r.names);
    EXPECT_EQ(back.p.size(), r.p.size());
    EXPECT_EQ(back.visible, r.visible);
    for (size_t i = 0; i < r.p.size(); ++i)
      if (r.visible[i / 3]) {
        EXPECT_EQ(back.p[i], r.p[i]) << i;  // shortest exact float text
      }
    EXPECT_EQ(back.time, r.time);
    EXPECT_NEAR(back.rate_hz, 120.0, 1e-9);
  }
  testing::TempDir dir;
  write_marker_csv(dir.file("m.csv"), r);
  EXPECT_EQ(read_marker_csv(dir.file("m.csv")).visible, r.visible);
  MarkerRecording bad = r;
  bad.names[0] = "a,b";
  EXPECT_THROW(marker_csv_to_string(bad), core::InputError);
}

TEST(MarkerCsvErrors, NameLineAndColumn) {
  const std::string head = "time,a.x,a.y,a.z\n";
  std::string e = error_of(head + "0,1,2,3\n0.1,1,two,3\n");
  EXPECT_NE(e.find("test.csv:3: column 3 ('a.y'): 'two' is not a number"), std::string::npos) << e;
  e = error_of(head + "0,1,2,3\n0.1,1,-inf,3\n");
  EXPECT_NE(e.find("test.csv:3: column 3 ('a.y'): '-inf' is not a finite number"), std::string::npos) << e;
  // A partial last row (a file cut short): the complete rows before it, with a warning;
  // strict refuses it, and a partial row before others is always an error.
  CsvReadOptions strict;
  strict.strict = true;
  e = error_of(head + "0,1,2,3\n0.1,1,2\n", strict);
  EXPECT_NE(e.find("test.csv:3: row has 3 fields; expected 4"), std::string::npos) << e;
  CsvReadOptions rate;
  rate.rate_hz = 10.0;  // one complete row cannot give the rate
  const MarkerRecording cut = marker_csv_from_string(head + "0,1,2,3\n0.1,1,2\n", "test.csv", rate);
  EXPECT_EQ(cut.num_frames(), 1);
  e = error_of(head + "0,1,2,3\n0.1,1,2\n0.2,1,2,3\n");
  EXPECT_NE(e.find("test.csv:3: row has 3 fields; expected 4"), std::string::npos) << e;
  e = error_of(head + "0,1,2,3\n0,1,2,3\n");
  EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
  e = error_of(head + "x,1,2,3\n");
  EXPECT_NE(e.find("column 1 ('time')"), std::string::npos) << e;
  EXPECT_NE(error_of("a.x,a.y,a.z\n1,2,3\n").find("no time column"), std::string::npos);
  EXPECT_NE(error_of("time,a.x,a.y\n0,1,2\n").find("marker 'a' has no Z column"), std::string::npos);
  EXPECT_NE(error_of("time,a.x,a.y,a.z,a.x\n").find("repeats a coordinate of marker 'a'"), std::string::npos);
  EXPECT_NE(error_of("time\n0\n1\n").find("no marker columns"), std::string::npos);
  EXPECT_NE(error_of("").find("no header row"), std::string::npos);
  EXPECT_NE(error_of(head + "0,1,2,3\n").find("cannot derive the frame rate from 1 row"), std::string::npos);
  CsvReadOptions o;
  o.units = "yd";
  EXPECT_NE(error_of(head, o).find("units is 'yd'"), std::string::npos);
  o = {};
  o.time_column = "clock";
  o.ignore_unknown_columns = true;  // else "time" itself is reported as an unknown column
  EXPECT_NE(error_of(head, o).find("no column named 'clock'"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack::io
