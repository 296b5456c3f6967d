// C3D reader on hand-built files (c3d_test_builder.h): every processor type and storage,
// labels beyond 255, analog samples in between, residuals, units, and broken files.
#include <cmath>
#include <fstream>

#include "c3d_test_builder.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/c3d.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

using testing::C3dBuilder;
using testing::Proc;

// 3 points, 4 frames; point 1 is invalid in frame 2.
C3dBuilder small_file(Proc proc, bool float_storage) {
  C3dBuilder b;
  b.proc = proc;
  b.float_storage = float_storage;
  b.scale = 0.1f;
  b.rate = 120.0f;
  b.labels = {"LMIF", "LTHF", "WHARHAR"};
  b.frames = 4;
  for (int t = 0; t < b.frames; ++t) {
    for (int m = 0; m < 3; ++m) {
      // Integer storage holds value / scale; these are chosen to be exact in both.
      const double x = 100.0 * m + 10.0 * t + 1.5, y = -50.0 + t, z = 1000.0 - 2.5 * m;
      const bool invalid = (m == 1 && t == 2);
      const double residual = invalid ? -1.0 : double(0x3E10);
      if (float_storage) b.samples.push_back({x, y, z, residual});
      else b.samples.push_back({x / 0.1, y / 0.1, z / 0.1, residual});
    }
  }
  return b;
}

C3dRecording parse(const std::vector<uint8_t>& bytes, const std::string& name = "test.c3d",
                   const C3dReadOptions& opt = {}) {
  return c3d_from_bytes(bytes.data(), bytes.size(), name, opt);
}

std::string error_of(const std::vector<uint8_t>& bytes) {
  return fingertrack::testing::error_of([&] { parse(bytes); });
}

class C3dEveryFormat : public ::testing::TestWithParam<std::tuple<Proc, bool>> {};

TEST_P(C3dEveryFormat, ReadsPointsResidualsAndVisibility) {
  const auto [proc, is_float] = GetParam();
  const C3dRecording r = parse(small_file(proc, is_float).build());
  const MarkerRecording& m = r.markers;
  EXPECT_EQ(int(r.info.processor), int(proc));
  EXPECT_EQ(r.info.float_storage, is_float);
  EXPECT_FLOAT_EQ(float(m.rate_hz), 120.0f);
  ASSERT_EQ(m.names, (std::vector<std::string>{"LMIF", "LTHF", "WHARHAR"}));
  ASSERT_EQ(m.num_frames(), 4);
  validate_marker_recording(m, "test");
  for (int t = 0; t < 4; ++t) {
    EXPECT_NEAR(m.time[size_t(t)], t / 120.0, 1e-9);
    for (int j = 0; j < 3; ++j) {
      if (j == 1 && t == 2) {
        EXPECT_FALSE(m.is_visible(t, j));
        EXPECT_TRUE(std::isnan(m.position(t, j).x()));
        continue;
      }
      ASSERT_TRUE(m.is_visible(t, j)) << t << " " << j;
      const Eigen::Vector3f p = m.position(t, j);
      EXPECT_NEAR(p.x(), (100.0 * j + 10.0 * t + 1.5) * 1e-3, 1e-6);
      EXPECT_NEAR(p.y(), (-50.0 + t) * 1e-3, 1e-6);
      EXPECT_NEAR(p.z(), (1000.0 - 2.5 * j) * 1e-3, 1e-6);
      // Residual word 0x3E10: cameras 2-6 (0x3E), residual 16 * |scale| = 1.6 mm.
      EXPECT_EQ(r.info.camera_mask[size_t(t * 3 + j)], 0x3E);
      EXPECT_NEAR(r.info.residual_m[size_t(t * 3 + j)], 16 * 0.1 * 1e-3, 1e-7);
    }
  }
  EXPECT_EQ(r.info.invalid_points, 1);
}

INSTANTIATE_TEST_SUITE_P(AllProcessorsAndStorages, C3dEveryFormat,
                         ::testing::Combine(::testing::Values(Proc::kIntel, Proc::kDec, Proc::kMips),
                                            ::testing::Bool()));

TEST(C3dReader, MoreThan255LabelsUseLabels2) {
  C3dBuilder b;
  b.frames = 2;
  for (int i = 0; i < 300; ++i) b.labels.push_back("M" + std::to_string(i));
  for (int t = 0; t < 2; ++t)
    for (int i = 0; i < 300; ++i) b.samples.push_back({double(i), double(t), 0.5, 0.0});
  const C3dRecording r = parse(b.build());
  ASSERT_EQ(r.markers.num_markers(), 300);
  EXPECT_EQ(r.markers.names[254], "M254");
  EXPECT_EQ(r.markers.names[255], "M255");
  EXPECT_EQ(r.markers.names[299], "M299");
  EXPECT_NEAR(r.markers.position(1, 299).x(), 0.299, 1e-6);
  EXPECT_NE(std::find(r.info.parameters.begin(), r.info.parameters.end(), "POINT:LABELS2"),
            r.info.parameters.end());
}

TEST(C3dReader, MissingBlankAndRepeatedLabels) {
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kQuiet);
  C3dBuilder b = small_file(Proc::kIntel, true);
  b.labels = {"A", "A", "unused"};
  b.labels_written = 2;  // the third point has no label
  C3dRecording r = parse(b.build());
  EXPECT_EQ(r.markers.names, (std::vector<std::string>{"A", "A#2", "POINT3"}));
  // Found by fuzz_c3d: a scalar char parameter holding NUL is an empty label, not "\0".
  b.labels = {"A", "B", "C"};
  b.labels_written = 2;
  testing::TestParameter p;
  p.group = "POINT";
  p.name = "LABELS2";
  p.type = -1;
  p.strings = {std::string(1, '\0')};
  b.extra = {p};
  r = parse(b.build());
  EXPECT_EQ(r.markers.names[2], "POINT3");
  // Zero-length strings take no bytes, so their count (here 255^4) is not bounded by the
  // file size: such a parameter must read as no text, not as billions of empty labels.
  p.strings.clear();
  p.dims = {0, 255, 255, 255, 255};
  b.extra = {p};
  r = parse(b.build());
  EXPECT_EQ(r.markers.names, (std::vector<std::string>{"A", "B", "POINT3"}));
  core::set_log_level(level);
}

TEST(C3dReader, SkipsInterleavedAnalogSamples) {
  for (bool is_float : {true, false}) {
    C3dBuilder b = small_file(Proc::kIntel, is_float);
    b.analog_channels = 3;
    b.analog_samples_per_frame = 5;
    const C3dRecording r = parse(b.build());
    EXPECT_EQ(r.info.analog_channels, 3);
    EXPECT_EQ(r.info.analog_samples_per_frame, 5);
    ASSERT_TRUE(r.markers.is_visible(3, 2));
    EXPECT_NEAR(r.markers.position(3, 2).x(), (200.0 + 30.0 + 1.5) * 1e-3, 1e-6);
    EXPECT_NEAR(r.markers.position(3, 0).z(), 1.0, 1e-6);
  }
}

TEST(C3dReader, NegativeResidualIsInvalidEvenWithCoordinates) {
  C3dBuilder b;
  b.labels = {"A"};
  b.frames = 2;
  b.samples = {{10, 20, 30, -1}, {10, 20, 30, -0.5}};
  const C3dRecording r = parse(b.build());
  EXPECT_FALSE(r.markers.is_visible(0, 0));
  EXPECT_FALSE(r.markers.is_visible(1, 0));
  EXPECT_EQ(r.info.invalid_points, 2);
  // Residual 0 (processed point) is valid.
  b.samples = {{10, 20, 30, 0}, {0, 0, 0, 0}};
  const C3dRecording r2 = parse(b.build());
  EXPECT_TRUE(r2.markers.is_visible(0, 0));
  EXPECT_TRUE(r2.markers.is_visible(1, 0));
  C3dReadOptions zero;
  zero.zero_is_missing = true;
  EXPECT_FALSE(parse(b.build(), "z.c3d", zero).markers.is_visible(1, 0));
}

TEST(C3dReader, UnitsMetresCentimetresMillimetres) {
  C3dBuilder b;
  b.labels = {"A"};
  b.frames = 1;
  b.samples = {{1.25, -2.0, 0.5, 0}};
  b.units = "m";
  EXPECT_NEAR(parse(b.build()).markers.position(0, 0).x(), 1.25, 1e-7);
  b.units = "cm";
  EXPECT_NEAR(parse(b.build()).markers.position(0, 0).x(), 0.0125, 1e-8);
  b.units = "mm";
  EXPECT_NEAR(parse(b.build()).markers.position(0, 0).x(), 0.00125, 1e-9);
  b.units = "";  // absent: the c3d default, millimetres
  const C3dRecording r = parse(b.build());
  EXPECT_TRUE(r.info.units_assumed);
  EXPECT_NEAR(r.markers.position(0, 0).y(), -0.002, 1e-9);
  b.units = "ft";
  EXPECT_NE(error_of(b.build()).find("POINT:UNITS is 'ft'"), std::string::npos);
}

TEST(C3dReader, GroupsAfterParametersAndLongParameterSections) {
  C3dBuilder b = small_file(Proc::kMips, true);
  b.groups_after_parameters = true;
  b.extra_parameter_bytes = 1500;  // section grows to several blocks
  const std::vector<uint8_t> bytes = b.build();
  const C3dRecording r = parse(bytes);
  EXPECT_GE(r.info.parameter_blocks, 4);
  EXPECT_EQ(r.markers.names[2], "WHARHAR");
  EXPECT_NEAR(r.markers.position(1, 2).x(), 0.2115, 1e-6);
}

TEST(C3dReader, DataStartFromParameterWhenHeaderWordIsUnusable) {
  C3dBuilder b = small_file(Proc::kDec, false);
  b.header_data_start = 0;
  const C3dRecording r = parse(b.build());
  EXPECT_EQ(r.info.data_start_block, 3);
  EXPECT_NEAR(r.markers.position(0, 0).x(), 0.0015, 1e-7);
  b.parameter_data_start = -2;  // and no POINT:DATA_START either
  EXPECT_NE(error_of(b.build()).find("data section starts at block 0"), std::string::npos);
}

TEST(C3dReader, ReadsFromFile) {
  testing::TempDir dir;
  const std::vector<uint8_t> bytes = small_file(Proc::kIntel, true).build();
  const std::string path = dir.file("a.c3d");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                               std::streamsize(bytes.size()));
  const C3dRecording r = read_c3d(path);
  EXPECT_EQ(r.markers.source, path);
  EXPECT_EQ(r.markers.num_frames(), 4);
  EXPECT_THROW(read_c3d(dir.file("missing.c3d")), core::InputError);
}

TEST(C3dReaderErrors, TruncatedFileNamesFileAndOffset) {
  const std::vector<uint8_t> full = small_file(Proc::kIntel, true).build();
  // Cut inside the header, inside the parameters and inside the first data frame.
  for (size_t cut : {size_t(0), size_t(100), size_t(600), size_t(1024 + 40)}) {
    std::vector<uint8_t> b(full.begin(), full.begin() + std::ptrdiff_t(cut));
    const std::string e = error_of(b);
    EXPECT_NE(e.find("test.c3d: byte "), std::string::npos) << cut << ": " << e;
  }
  std::vector<uint8_t> cut_data(full.begin(), full.begin() + 1024 + 40);
  EXPECT_NE(error_of(cut_data).find("frame count exceeds the file"), std::string::npos);
}

// Frames of 3 float points are 48 bytes from byte 1024: a cut after 2.5 frames holds 2.
TEST(C3dReader, TruncatedDataSectionReadsTheCompleteFrames) {
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kError);
  const std::vector<uint8_t> full = small_file(Proc::kIntel, true).build();
  const C3dRecording whole = parse(full);
  const std::vector<uint8_t> cut(full.begin(), full.begin() + 1024 + 48 * 2 + 24);
  const C3dRecording r = parse(cut);
  EXPECT_TRUE(r.info.truncated);
  EXPECT_EQ(r.info.declared_frames, 4);
  ASSERT_EQ(r.markers.num_frames(), 2);
  EXPECT_FALSE(whole.info.truncated);
  validate_marker_recording(r.markers, "cut");
  for (int t = 0; t < 2; ++t)
    for (int m = 0; m < 3; ++m) {
      EXPECT_EQ(r.markers.is_visible(t, m), whole.markers.is_visible(t, m));
      if (whole.markers.is_visible(t, m)) {
        EXPECT_EQ(r.markers.position(t, m), whole.markers.position(t, m));
      }
    }
  C3dReadOptions strict;
  strict.strict = true;
  try {
    parse(cut, "test.c3d", strict);
    ADD_FAILURE() << "strict read a truncated file";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds 2 complete frames"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse(full, "test.c3d", strict).markers.num_frames(), 4);
  core::set_log_level(level);
}

TEST(C3dReader, UnitsOnePerPoint) {
  C3dBuilder b = small_file(Proc::kIntel, true);
  b.point_units = {"m", "m", "m"};
  const C3dRecording r = parse(b.build());
  EXPECT_EQ(r.info.units, "m");
  EXPECT_FALSE(r.info.units_assumed);
  EXPECT_NEAR(r.markers.position(0, 2).z(), 1000.0 - 5.0, 1e-3);  // metres as stored
  b.point_units = {"mm", "", "mm"};  // a blank entry takes the others'
  EXPECT_NEAR(parse(b.build()).markers.position(0, 2).z(), 0.995, 1e-6);
  b.point_units = {"mm", "mm", "m"};
  const std::string e = error_of(b.build());
  EXPECT_NE(e.find("POINT:UNITS entry 3 is 'm'"), std::string::npos) << e;
}

TEST(C3dReaderErrors, EveryTruncationIsAnInputErrorOrItsCompleteFrames) {
  // Runs under ASan in the sanitizer build: no cut may read out of bounds. Integer frames of
  // 3 points are 24 bytes from byte 1024.
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kError);
  const std::vector<uint8_t> full = small_file(Proc::kMips, false).build();
  const C3dRecording whole = parse(full);
  ASSERT_EQ(whole.info.data_start_block, 3);
  C3dReadOptions strict;
  strict.strict = true;
  for (size_t cut = 0; cut < full.size(); ++cut) {
    std::vector<uint8_t> b(full.begin(), full.begin() + std::ptrdiff_t(cut));
    const int64_t complete = cut < 1024 ? 0 : std::min<int64_t>(4, int64_t(cut - 1024) / 24);
    if (complete == 0) {
      EXPECT_NE(error_of(b).find("test.c3d"), std::string::npos) << cut;
      continue;
    }
    const C3dRecording r = parse(b);
    ASSERT_EQ(r.markers.num_frames(), complete) << cut;
    EXPECT_EQ(r.info.truncated, complete < 4) << cut;
    EXPECT_EQ(r.markers.visible, std::vector<uint8_t>(whole.markers.visible.begin(),
                                                      whole.markers.visible.begin() + complete * 3))
        << cut;
    if (complete < 4) {
      EXPECT_THROW(parse(b, "test.c3d", strict), core::InputError) << cut;
    }
  }
  core::set_log_level(level);
}

TEST(C3dReaderErrors, EveryCorruptedByteIsHandled) {
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kQuiet);  // corrupt counts make the reader warn a lot
  const std::vector<uint8_t> full = small_file(Proc::kIntel, true).build();
  int refused = 0, read = 0;
  for (size_t i = 0; i < 512 + 512; ++i) {
    for (uint8_t v : {uint8_t(0x00), uint8_t(0xff), uint8_t(0x7f), uint8_t(0x80)}) {
      std::vector<uint8_t> b = full;
      b[i] = v;
      C3dRecording r;
      try {
        r = parse(b);
      } catch (const core::InputError& e) {
        // Every refusal names the file in one line.
        EXPECT_EQ(std::string(e.what()).rfind("test.c3d", 0), 0u) << i << ": " << e.what();
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << i;
        ++refused;
        continue;
      }
      // What is read is a valid recording of the file's points.
      EXPECT_NO_THROW(validate_marker_recording(r.markers, "corrupt")) << i;
      EXPECT_EQ(r.markers.num_markers(), r.info.num_points) << i;
      EXPECT_LE(r.markers.num_frames(), r.info.declared_frames) << i;
      ++read;
    }
  }
  // Both outcomes occur: the header key / processor bytes are refused, label bytes are not.
  EXPECT_GT(refused, 0);
  EXPECT_GT(read, 0);
  core::set_log_level(level);
}

TEST(C3dReaderErrors, ParameterSectionOutsideTheFile) {
  std::vector<uint8_t> b = small_file(Proc::kIntel, true).build();
  b[0] = 200;  // parameter section at block 200
  EXPECT_NE(error_of(b).find("outside the file"), std::string::npos);
  b = small_file(Proc::kIntel, true).build();
  b[512 + 2] = 100;  // 100 parameter blocks
  EXPECT_NE(error_of(b).find("beyond the end of the file"), std::string::npos);
}

TEST(C3dReaderErrors, FrameCountBeyondTheFile) {
  // The Optotrak case: the header announces far more frames than the file holds.
  C3dBuilder b = small_file(Proc::kIntel, true);
  b.header_last_frame = 500;
  C3dReadOptions strict;
  strict.strict = true;
  std::string e;
  try {
    parse(b.build(), "test.c3d", strict);
  } catch (const core::InputError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("500 frames"), std::string::npos) << e;
  EXPECT_NE(e.find("exceeds the file"), std::string::npos) << e;
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kError);
  // The data block is padded to 512 bytes: 10 complete 48-byte frames of the 500 (the last
  // six all zeros, as a reference reader reads them too).
  const C3dRecording r = parse(b.build());
  core::set_log_level(level);
  EXPECT_EQ(r.info.declared_frames, 500);
  EXPECT_TRUE(r.info.truncated);
  EXPECT_EQ(r.markers.num_frames(), 10);  // 512 bytes of the data block / 48 per frame
}

TEST(C3dReaderErrors, HugeFrameAndAnalogCountsDoNotOverflow) {
  // 2^32 - 1 frames (TRIAL fields) x 65535 channels x 65535 samples: the data size does
  // not fit 64 bits; it must still be refused, not wrapped into a small number.
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kQuiet);
  C3dBuilder b;
  b.labels = {"A"};
  b.frames = 0;
  b.header_last_frame = 65535;
  b.analog_channels = 65535;
  b.analog_samples_per_frame = 65535;
  testing::TestParameter start, end;
  start.group = end.group = "TRIAL";
  start.name = "ACTUAL_START_FIELD";
  end.name = "ACTUAL_END_FIELD";
  start.dims = end.dims = {2};
  start.numbers = {1, 0};
  end.numbers = {65535, 65535};
  b.extra = {start, end};
  const std::string e = error_of(b.build());
  EXPECT_NE(e.find("4294967295 frames"), std::string::npos) << e;
  EXPECT_NE(e.find("exceeds the file"), std::string::npos) << e;
  core::set_log_level(level);
}

TEST(C3dReaderErrors, NanAndInfCoordinates) {
  for (double bad : {double(NAN), double(INFINITY)}) {
    C3dBuilder b = small_file(Proc::kIntel, true);
    b.samples[4][1] = bad;  // frame 1, point 1, Y
    const std::string e = error_of(b.build());
    EXPECT_NE(e.find("test.c3d: byte "), std::string::npos) << e;
    EXPECT_NE(e.find("frame 2 point 'LTHF' Y"), std::string::npos) << e;
  }
  // In an invalid point the coordinates carry no meaning: no error.
  C3dBuilder b = small_file(Proc::kIntel, true);
  b.samples[7][0] = NAN;  // frame 2, point 1 is invalid
  EXPECT_NO_THROW(parse(b.build()));
}

TEST(C3dReaderErrors, NotAC3dAndBadProcessor) {
  std::vector<uint8_t> b = small_file(Proc::kIntel, true).build();
  b[1] = 0x51;
  EXPECT_NE(error_of(b).find("not a C3D file"), std::string::npos);
  b = small_file(Proc::kIntel, true).build();
  b[512 + 3] = 99;
  EXPECT_NE(error_of(b).find("processor type 99"), std::string::npos);
}

TEST(C3dReaderErrors, BrokenParameterRecords) {
  std::vector<uint8_t> b = small_file(Proc::kIntel, true).build();
  // First record (group POINT, name length 5) at 516: next-record offset at 516 + 2 + 5.
  b[516 + 7] = 0xff;
  b[516 + 8] = 0xff;  // offset 65535: far outside the section
  const std::string e = error_of(b);
  EXPECT_NE(e.find("test.c3d: byte "), std::string::npos) << e;
  b = small_file(Proc::kIntel, true).build();
  b[516 + 1] = 0;  // group id 0
  EXPECT_NE(error_of(b).find("group id 0"), std::string::npos);
}

TEST(C3dReaderErrors, ScaleAndRateMustBeUsable) {
  C3dBuilder b = small_file(Proc::kIntel, false);
  b.rate = 0.0f;
  EXPECT_NE(error_of(b.build()).find("POINT:RATE"), std::string::npos);
  b = small_file(Proc::kIntel, false);
  b.labels.clear();
  b.samples.clear();
  EXPECT_NE(error_of(b.build()).find("no 3D points"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack::io
