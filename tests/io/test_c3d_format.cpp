// Number codecs of the three C3D processor types, checked against hand-computed bytes.
#include <cmath>
#include <limits>

#include "fingertrack/io/c3d.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

float decode(std::initializer_list<int> bytes, C3dProcessor p) {
  uint8_t b[4];
  int i = 0;
  for (int x : bytes) b[i++] = uint8_t(x);
  float v = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(c3d_decode_float(b, p, &v));
  return v;
}

TEST(C3dFormat, DecFloatsFromHandComputedBytes) {
  // 1.0 = 0.5 * 2^1: exponent 129, fraction 0 -> first word 0x4080, stored 80 40 00 00.
  EXPECT_EQ(decode({0x80, 0x40, 0x00, 0x00}, C3dProcessor::kDec), 1.0f);
  // -2.5 = -0.625 * 2^2: sign, exponent 130, fraction .01 -> 0xC120 -> 20 C1 00 00.
  EXPECT_EQ(decode({0x20, 0xC1, 0x00, 0x00}, C3dProcessor::kDec), -2.5f);
  // 0.1: VAX longword 0xCCCD3ECC (words 3ECC, CCCD) -> bytes CC 3E CD CC; equals the IEEE
  // float 0.4 (0x3ECCCCCD) with words swapped, divided by 4.
  EXPECT_EQ(decode({0xCC, 0x3E, 0xCD, 0xCC}, C3dProcessor::kDec), 0.1f);
  // 100.0 = 0.78125 * 2^7: exponent 135 (0x87), fraction .1001 -> 0x43C8 -> C8 43 00 00.
  EXPECT_EQ(decode({0xC8, 0x43, 0x00, 0x00}, C3dProcessor::kDec), 100.0f);
  // Zero exponent with the sign clear is zero whatever the fraction.
  EXPECT_EQ(decode({0x00, 0x00, 0x00, 0x00}, C3dProcessor::kDec), 0.0f);
  EXPECT_EQ(decode({0x7f, 0x00, 0x12, 0x34}, C3dProcessor::kDec), 0.0f);
  // Exponent 255 is an ordinary (huge) number on a VAX, not Inf / NaN: 0.5 * 2^127.
  const float big = decode({0x80, 0x7f, 0x00, 0x00}, C3dProcessor::kDec);
  EXPECT_TRUE(std::isfinite(big));
  EXPECT_EQ(big, std::ldexp(1.0f, 126));
  // Sign set, exponent zero: the reserved operand -> decode reports failure.
  const uint8_t reserved[4] = {0x00, 0x80, 0x00, 0x00};
  float v = 0;
  EXPECT_FALSE(c3d_decode_float(reserved, C3dProcessor::kDec, &v));
}

TEST(C3dFormat, IntelAndMipsFloats) {
  EXPECT_EQ(decode({0x00, 0x00, 0x80, 0x3F}, C3dProcessor::kIntel), 1.0f);
  EXPECT_EQ(decode({0x3F, 0x80, 0x00, 0x00}, C3dProcessor::kMips), 1.0f);
  EXPECT_EQ(decode({0xC0, 0x20, 0x00, 0x00}, C3dProcessor::kMips), -2.5f);
  EXPECT_TRUE(std::isnan(decode({0x00, 0x00, 0xC0, 0x7F}, C3dProcessor::kIntel)));
}

TEST(C3dFormat, Int16ByteOrder) {
  const uint8_t le[2] = {0x34, 0x12}, be[2] = {0x12, 0x34};
  EXPECT_EQ(c3d_decode_int16(le, C3dProcessor::kIntel), 0x1234);
  EXPECT_EQ(c3d_decode_int16(le, C3dProcessor::kDec), 0x1234);
  EXPECT_EQ(c3d_decode_int16(be, C3dProcessor::kMips), 0x1234);
  const uint8_t minus_one[2] = {0xff, 0xff};
  EXPECT_EQ(c3d_decode_int16(minus_one, C3dProcessor::kMips), -1);
  uint8_t out[2];
  c3d_encode_int16(-2, C3dProcessor::kMips, out);
  EXPECT_EQ(out[0], 0xff);
  EXPECT_EQ(out[1], 0xfe);
  c3d_encode_int16(0x1234, C3dProcessor::kIntel, out);
  EXPECT_EQ(out[0], 0x34);
  EXPECT_EQ(out[1], 0x12);
}

TEST(C3dFormat, EncodeMatchesHandComputedBytesAndRoundTrips) {
  uint8_t b[4];
  c3d_encode_float(1.0f, C3dProcessor::kDec, b);
  EXPECT_EQ(b[0], 0x80);
  EXPECT_EQ(b[1], 0x40);
  EXPECT_EQ(b[2], 0x00);
  EXPECT_EQ(b[3], 0x00);
  c3d_encode_float(0.1f, C3dProcessor::kDec, b);
  EXPECT_EQ(b[0], 0xCC);
  EXPECT_EQ(b[1], 0x3E);
  EXPECT_EQ(b[2], 0xCD);
  EXPECT_EQ(b[3], 0xCC);
  c3d_encode_float(-2.5f, C3dProcessor::kMips, b);
  EXPECT_EQ(b[0], 0xC0);
  EXPECT_EQ(b[1], 0x20);
  for (C3dProcessor p : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (float x : {0.0f, 1.0f, -1.0f, 0.1f, 123.456f, -98765.4f, 1e-30f, 3e37f, -7.5e-12f}) {
      c3d_encode_float(x, p, b);
      float y = 0;
      ASSERT_TRUE(c3d_decode_float(b, p, &y));
      EXPECT_EQ(x, y) << to_string(p) << " " << x;
    }
  }
}

}  // namespace
}  // namespace fingertrack::io
