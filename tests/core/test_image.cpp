// Raster drawing, the 5x7 font and the PNG encoder, checked by a minimal PNG reader written
// here (chunk CRCs, zlib stored blocks, Adler-32, filter bytes) against the pixels.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/image.h"
#include "test_support.h"

namespace fingertrack::core {
namespace {

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

// Decodes what encode_png writes (8-bit RGB, stored deflate blocks); fails the test otherwise.
std::vector<uint8_t> decode(const std::vector<uint8_t>& png, int* w, int* h) {
  const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_EQ(std::memcmp(png.data(), sig, 8), 0);
  std::vector<uint8_t> z;
  size_t pos = 8;
  std::vector<std::string> types;
  while (pos + 12 <= png.size()) {
    const uint32_t n = be32(&png[pos]);
    const std::string type(reinterpret_cast<const char*>(&png[pos + 4]), 4);
    types.push_back(type);
    EXPECT_EQ(crc32(&png[pos + 4], n + 4), be32(&png[pos + 8 + n])) << type;
    if (type == "IHDR") {
      *w = int(be32(&png[pos + 8]));
      *h = int(be32(&png[pos + 12]));
      EXPECT_EQ(png[pos + 16], 8);  // bit depth
      EXPECT_EQ(png[pos + 17], 2);  // RGB
    } else if (type == "IDAT") {
      z.insert(z.end(), png.begin() + std::ptrdiff_t(pos + 8), png.begin() + std::ptrdiff_t(pos + 8 + n));
    }
    pos += 12 + n;
  }
  EXPECT_EQ(pos, png.size());
  EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
  EXPECT_EQ((z[0] * 256 + z[1]) % 31, 0);  // zlib header check
  std::vector<uint8_t> raw;
  size_t p = 2;
  for (bool last = false; !last;) {
    last = z[p] & 1;
    EXPECT_EQ(z[p] >> 1, 0);  // stored
    const size_t n = z[p + 1] | z[p + 2] << 8;
    EXPECT_EQ(n ^ 0xffff, size_t(z[p + 3] | z[p + 4] << 8));
    raw.insert(raw.end(), z.begin() + std::ptrdiff_t(p + 5), z.begin() + std::ptrdiff_t(p + 5 + n));
    p += 5 + n;
  }
  EXPECT_EQ(be32(&z[p]), adler32(raw.data(), raw.size()));
  std::vector<uint8_t> rgb;
  const size_t stride = size_t(*w) * 3 + 1;
  EXPECT_EQ(raw.size(), stride * size_t(*h));
  for (int y = 0; y < *h; ++y) {
    EXPECT_EQ(raw[size_t(y) * stride], 0);  // filter none
    rgb.insert(rgb.end(), raw.begin() + std::ptrdiff_t(size_t(y) * stride + 1),
               raw.begin() + std::ptrdiff_t(size_t(y + 1) * stride));
  }
  return rgb;
}

TEST(Checksums, KnownValues) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0xCBF43926u);
  const std::string w = "Wikipedia";
  EXPECT_EQ(adler32(reinterpret_cast<const uint8_t*>(w.data()), w.size()), 0x11E60398u);
}

TEST(Image, PngHoldsThePixelsExactly) {
  // Wider than one stored block (65535 bytes) so the block split is exercised.
  Image img(300, 90, {10, 20, 30});
  img.line(0, 0, 299, 89, {255, 0, 0}, 3);
  img.disc(150, 45, 10, {0, 255, 0});
  img.text(5, 5, "Marker1-X", {0, 0, 255}, 2);
  int w = 0, h = 0;
  const std::vector<uint8_t> rgb = decode(encode_png(img), &w, &h);
  EXPECT_EQ(w, 300);
  EXPECT_EQ(h, 90);
  EXPECT_EQ(rgb, img.pixels());
  testing::TempDir dir;
  write_png(dir.file("a.png"), img);
  const std::string file = read_text_file(dir.file("a.png"));
  EXPECT_EQ(std::vector<uint8_t>(file.begin(), file.end()), encode_png(img));
}

TEST(Image, DrawingLandsWhereAsked) {
  const Rgb white{255, 255, 255}, ink{0, 0, 0};
  Image img(40, 20);
  img.text(0, 0, "I", ink);
  // 'I': the middle column full height, serifs at top and bottom.
  for (int y = 0; y < 7; ++y) EXPECT_EQ(img.at(2, y).r, 0) << y;
  EXPECT_EQ(img.at(1, 0).r, 0);
  EXPECT_EQ(img.at(1, 3).r, 255);
  EXPECT_EQ(img.at(0, 3).r, 255);
  EXPECT_EQ(img.at(2, 7).r, 255);
  img.disc(30, 10, 3, ink);
  EXPECT_EQ(img.at(30, 10).r, 0);
  EXPECT_EQ(img.at(33, 10).r, 0);
  EXPECT_EQ(img.at(34, 10).r, 255);
  EXPECT_EQ(img.at(33, 13).r, 255);
  // Outside the image: clipped, no error; non-finite coordinates draw nothing.
  img.line(-100, -100, 1e4, 5, ink);
  img.disc(NAN, 3, 2, ink);
  img.set(-1, 50, ink);
  EXPECT_EQ(Image::text_width("abc", 2), 36);
  EXPECT_THROW(Image(0, 10), InputError);
  (void)white;
}

}  // namespace
}  // namespace fingertrack::core
