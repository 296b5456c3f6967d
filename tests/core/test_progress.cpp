// Progress output in plain (non-terminal) and live mode, and duration formatting.
#include <gmock/gmock.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "fingertrack/core/progress.h"

namespace fingertrack::core {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// Everything written to a tmpfile so far.
std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[1024];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fseek(f, 0, SEEK_END);
  return s;
}

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

TEST(FormatDuration, Ranges) {
  EXPECT_EQ(Progress::format_duration(0.0), "0.0s");
  EXPECT_EQ(Progress::format_duration(4.24), "4.2s");
  EXPECT_EQ(Progress::format_duration(59.94), "59.9s");
  EXPECT_EQ(Progress::format_duration(60.0), "1m00s");
  EXPECT_EQ(Progress::format_duration(83.0), "1m23s");
  EXPECT_EQ(Progress::format_duration(3599.0), "59m59s");
  EXPECT_EQ(Progress::format_duration(3600.0), "1h00m");
  EXPECT_EQ(Progress::format_duration(2 * 3600.0 + 5 * 60 + 30), "2h05m");
  EXPECT_EQ(Progress::format_duration(-1.0), "?");
  EXPECT_EQ(Progress::format_duration(std::nan("")), "?");
  EXPECT_EQ(Progress::format_duration(1.0 / 0.0), "?");
}

TEST(Progress, PlainModePrintsOnlyAtIntervalsAndAtTheEnd) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress::Options o;
    o.force_tty = 0;
    o.plain_interval_s = 3600.0;  // never during the test
    o.unit = "frames";
    Progress p("fuse S1_01", 200, o, f);
    for (int i = 0; i < 200; ++i) p.add();
    EXPECT_EQ(contents(f), "");
    p.set_status("rms 1.2 mm");
    p.finish();
    const std::string out = contents(f);
    EXPECT_EQ(count_lines(out), 1);
    EXPECT_THAT(out, HasSubstr("fuse S1_01: 200/200 frames (100%)"));
    EXPECT_THAT(out, HasSubstr("frames/s"));
    EXPECT_THAT(out, HasSubstr("took "));
    EXPECT_THAT(out, HasSubstr("rms 1.2 mm"));
    EXPECT_THAT(out, Not(HasSubstr("\r")));
    p.finish();  // idempotent
    EXPECT_EQ(count_lines(contents(f)), 1);
  }
  EXPECT_EQ(count_lines(contents(f)), 1);  // the destructor does not print again
  std::fclose(f);
}

TEST(Progress, PlainModeIntervalAndEta) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    // Scoped: the destructor prints the final line, so it must run before fclose (it once
    // ran after it and wrote through a dangling FILE*, crashing the test now and then).
    Progress::Options o;
    o.force_tty = 0;
    o.plain_interval_s = 0.0;  // every update
    double now = 100.0;
    o.clock = [&now] { return now; };
    Progress p("train", 10, o, f);
    now += 2.0;  // 5 frames in 2 s: 2 s left
    p.set(5);
    const std::string out = contents(f);
    EXPECT_EQ(count_lines(out), 1);
    EXPECT_THAT(out, HasSubstr("train: 5/10 frames (50%)"));
    EXPECT_THAT(out, HasSubstr("ETA 2.0s"));
  }
  EXPECT_EQ(count_lines(contents(f)), 2);  // plus the final line from the destructor
  std::fclose(f);
}

TEST(Progress, UnknownTotalAndDestructorFinishes) {
  std::FILE* f = std::tmpfile();
  {
    Progress::Options o;
    o.force_tty = 0;
    o.unit = "steps";
    Progress p("stream", 0, o, f);
    p.add(7);
  }
  const std::string out = contents(f);
  EXPECT_EQ(count_lines(out), 1);
  EXPECT_THAT(out, HasSubstr("stream: 7 steps"));
  EXPECT_THAT(out, Not(HasSubstr("%")));
  std::fclose(f);
}

TEST(Progress, DisabledPrintsNothing) {
  std::FILE* f = std::tmpfile();
  {
    Progress::Options o;
    o.enabled = false;
    o.plain_interval_s = 0.0;
    Progress p("quiet", 3, o, f);
    p.add(3);
    p.finish();
  }
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

TEST(Progress, LiveModeRedrawsOneLine) {
  std::FILE* f = std::tmpfile();
  Progress::Options o;
  o.force_tty = 1;
  double now = 0.0;
  o.clock = [&now] { return now; };
  Progress p("sim", 4, o, f);
  p.set(1);  // no time has passed: not redrawn
  now = 0.12;
  p.set(2);  // more than 0.1 s since the start: redrawn
  p.finish();
  const std::string out = contents(f);
  EXPECT_THAT(out, HasSubstr("\r\033[Ksim: 2/4"));
  EXPECT_THAT(out, Not(HasSubstr("sim: 1/4")));
  EXPECT_THAT(out, HasSubstr("\r\033[Ksim: 2/4 frames (50%)"));
  EXPECT_EQ(count_lines(out), 1);  // only the final line ends with a newline
  EXPECT_EQ(out.back(), '\n');
  std::fclose(f);
}

}  // namespace
}  // namespace fingertrack::core
