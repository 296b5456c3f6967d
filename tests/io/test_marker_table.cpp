// The pieces shared by the table readers (lines, cells, trailing fields, byte order mark)
// and the reader chosen by extension.
#include "fingertrack/core/error.h"
#include "fingertrack/io/marker_table.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

TEST(MarkerTable, ByteOrderMarkLineEndingsAndBlankLines) {
  const std::string text = "\xEF\xBB\xBFtime,a.x,a.y,a.z\r\n\r\n0,1,2,3\r\n  \r\n0.5,+4,5e-1,-6\r\n\r\n";
  const MarkerRecording r = marker_csv_from_string(text, "bom.csv");
  ASSERT_EQ(r.names, std::vector<std::string>{"a"});
  ASSERT_EQ(r.num_frames(), 2);
  EXPECT_FLOAT_EQ(r.position(1, 0).x(), 4.0f);
  EXPECT_FLOAT_EQ(r.position(1, 0).y(), 0.5f);
  EXPECT_FLOAT_EQ(r.position(1, 0).z(), -6.0f);
  EXPECT_DOUBLE_EQ(r.rate_hz, 2.0);
}

TEST(MarkerTable, LineNumbersCountBlankAndCommentLines) {
  try {
    marker_csv_from_string("# c\n\ntime,a.x,a.y,a.z\n\n0,1,2,3\n1,1,2,3,4,5\n", "n.csv");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("n.csv:6: row has 6 fields"), std::string::npos) << e.what();
  }
}

TEST(MarkerTable, CellsOutOfRangeAreNotFinite) {
  try {
    marker_csv_from_string("time,a.x,a.y,a.z\n0,1,2,1e999\n", "r.csv", [] {
      CsvReadOptions o;
      o.rate_hz = 1;
      return o;
    }());
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'1e999' is not a finite number"), std::string::npos) << e.what();
  }
}

TEST(MarkerFile, ChoosesTheReaderByExtension) {
  testing::TempDir dir;
  MarkerRecording r;
  r.names = {"a"};
  r.rate_hz = 10;
  r.resize(3);
  r.set(1, 0, Eigen::Vector3f(1, 2, 3));
  write_marker_csv(dir.file("x.CSV"), r);
  EXPECT_EQ(read_marker_file(dir.file("x.CSV")).visible, r.visible);
  const MarkerRecording tsv = read_marker_file(testing::shared_data("qualisys-glove/recording.tsv"));
  EXPECT_EQ(tsv.num_markers(), 21);
  try {
    read_marker_file(dir.file("x.trc"));
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown marker file type '.trc'"), std::string::npos);
  }
}

}  // namespace
}  // namespace fingertrack::io
