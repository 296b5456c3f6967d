// C3D writer: round trips through the reader for both storages and units, label
// parameters beyond 255 markers, long recordings, and the bytes it puts in the header.
#include <cmath>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/c3d.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

MarkerRecording random_recording(int markers, int frames, double rate, unsigned seed) {
  MarkerRecording r;
  for (int m = 0; m < markers; ++m) r.names.push_back("marker_" + std::to_string(m));
  r.rate_hz = rate;
  r.resize(frames);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-1.5f, 2.5f);
  std::uniform_int_distribution<int> occl(0, 9);
  for (int t = 0; t < frames; ++t)
    for (int m = 0; m < markers; ++m) {
      if (occl(rng) == 0) continue;  // ~10 % missing
      r.set(t, m, Eigen::Vector3f(pos(rng), pos(rng), pos(rng)));
    }
  return r;
}

C3dRecording round_trip(const MarkerRecording& r, const C3dWriteOptions& o) {
  const std::vector<uint8_t> bytes = c3d_to_bytes(r, o);
  return c3d_from_bytes(bytes.data(), bytes.size(), "rt.c3d");
}

void expect_same(const MarkerRecording& a, const MarkerRecording& b, double tol) {
  ASSERT_EQ(a.names, b.names);
  ASSERT_EQ(a.num_frames(), b.num_frames());
  EXPECT_FLOAT_EQ(float(a.rate_hz), float(b.rate_hz));
  double worst = 0;
  for (int64_t t = 0; t < a.num_frames(); ++t)
    for (int m = 0; m < a.num_markers(); ++m) {
      ASSERT_EQ(a.is_visible(t, m), b.is_visible(t, m)) << t << " " << m;
      if (a.is_visible(t, m))
        worst = std::max(worst, double((a.position(t, m) - b.position(t, m)).cwiseAbs().maxCoeff()));
    }
  EXPECT_LE(worst, tol);
}

TEST(C3dWriter, FloatStorageMillimetresRoundTrip) {
  const MarkerRecording r = random_recording(9, 50, 60.0, 1);
  const C3dRecording back = round_trip(r, {});
  EXPECT_TRUE(back.info.float_storage);
  EXPECT_EQ(back.info.processor, C3dProcessor::kIntel);
  EXPECT_EQ(back.info.units, "mm");
  EXPECT_LT(back.info.point_scale, 0);
  // metres -> float mm -> metres: a few float ulps of 2.5 m.
  expect_same(r, back.markers, 1e-6);
}

TEST(C3dWriter, IntegerStorageQuantisesToTheScale) {
  const MarkerRecording r = random_recording(9, 50, 100.0, 2);
  C3dWriteOptions o;
  o.storage = C3dStorage::kInteger;
  const C3dRecording back = round_trip(r, o);
  EXPECT_FALSE(back.info.float_storage);
  const double scale_m = back.info.point_scale * 1e-3;  // scale is in mm
  EXPECT_GT(scale_m, 0);
  EXPECT_LT(scale_m, 2.5 / 32000 * 1.01);
  expect_same(r, back.markers, scale_m / 2 + 1e-7);
}

TEST(C3dWriter, MetreUnitsBothStorages) {
  const MarkerRecording r = random_recording(4, 20, 120.0, 3);
  for (C3dStorage s : {C3dStorage::kFloat, C3dStorage::kInteger}) {
    C3dWriteOptions o;
    o.units = "m";
    o.storage = s;
    const C3dRecording back = round_trip(r, o);
    EXPECT_EQ(back.info.units, "m");
    expect_same(r, back.markers, s == C3dStorage::kFloat ? 1e-7 : 2.5 / 32000);
  }
}

TEST(C3dWriter, ManyMarkersGetLabels2AndLabels3) {
  const MarkerRecording r = random_recording(600, 3, 50.0, 4);
  const C3dRecording back = round_trip(r, {});
  const auto& p = back.info.parameters;
  for (const char* name : {"POINT:LABELS", "POINT:LABELS2", "POINT:LABELS3"})
    EXPECT_NE(std::find(p.begin(), p.end(), name), p.end()) << name;
  EXPECT_EQ(std::find(p.begin(), p.end(), "POINT:LABELS4"), p.end());
  expect_same(r, back.markers, 1e-6);
}

TEST(C3dWriter, MoreThan65535FramesUseTrialFields) {
  const MarkerRecording r = random_recording(1, 70000, 1000.0, 5);
  const C3dRecording back = round_trip(r, {});
  EXPECT_EQ(back.markers.num_frames(), 70000);
  expect_same(r, back.markers, 1e-6);
}

TEST(C3dWriter, HeaderBytesFollowTheSpecification) {
  const MarkerRecording r = random_recording(2, 5, 200.0, 6);
  const std::vector<uint8_t> b = c3d_to_bytes(r, {});
  ASSERT_GE(b.size(), 1536u);
  EXPECT_EQ(b.size() % 512, 0u);
  EXPECT_EQ(b[0], 2);          // parameters in block 2
  EXPECT_EQ(b[1], 0x50);
  EXPECT_EQ(b[512 + 3], 84);   // Intel
  EXPECT_EQ(c3d_decode_int16(&b[2], C3dProcessor::kIntel), 2);   // points
  EXPECT_EQ(c3d_decode_int16(&b[8], C3dProcessor::kIntel), 5);   // last frame
  float rate = 0;
  ASSERT_TRUE(c3d_decode_float(&b[20], C3dProcessor::kIntel, &rate));
  EXPECT_EQ(rate, 200.0f);
  const int data_block = c3d_decode_int16(&b[16], C3dProcessor::kIntel);
  EXPECT_EQ(data_block, 2 + b[512 + 2]);
}

TEST(C3dWriter, FileRoundTripAndNothingLeftOnError) {
  testing::TempDir dir;
  const MarkerRecording r = random_recording(3, 10, 90.0, 7);
  write_c3d(dir.file("out.c3d"), r);
  expect_same(r, read_c3d(dir.file("out.c3d")).markers, 1e-6);

  MarkerRecording bad = r;
  bad.p[0] = 1.0f;
  bad.visible[0] = 0;  // invisible but not NaN: rejected before anything is written
  EXPECT_THROW(write_c3d(dir.file("bad.c3d"), bad), core::InputError);
  EXPECT_FALSE(core::path_exists(dir.file("bad.c3d")));
}

TEST(C3dWriter, TinyCoordinatesKeepAUsableScale) {
  // Found by fuzz_c3d: max |x| / 32000 underflowed the float POINT:SCALE to -0.
  MarkerRecording r;
  r.names = {"a"};
  r.rate_hz = 10;
  r.resize(2);
  r.set(0, 0, Eigen::Vector3f(1e-40f, 0, 0));
  for (C3dStorage s : {C3dStorage::kFloat, C3dStorage::kInteger}) {
    C3dWriteOptions o;
    o.storage = s;
    const C3dRecording back = round_trip(r, o);
    EXPECT_NE(back.info.point_scale, 0.0);
    EXPECT_EQ(back.markers.visible, r.visible);
  }
}

TEST(C3dWriter, RejectsBadOptionsAndUnwritableRecordings) {
  const MarkerRecording r = random_recording(2, 2, 30.0, 8);
  C3dWriteOptions o;
  o.units = "inch";
  try {
    c3d_to_bytes(r, o);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("units is 'inch'"), std::string::npos);
  }
  MarkerRecording longname = r;
  longname.names[0] = std::string(300, 'a');
  EXPECT_THROW(c3d_to_bytes(longname, {}), core::InputError);
  MarkerRecording none;
  none.rate_hz = 30;
  EXPECT_THROW(c3d_to_bytes(none, {}), core::InputError);
  MarkerRecording huge = r;
  huge.set(0, 0, Eigen::Vector3f(1e36f, 0, 0));  // 1e39 mm does not fit a float
  EXPECT_THROW(c3d_to_bytes(huge, {}), core::InputError);
}

}  // namespace
}  // namespace fingertrack::io
