#pragma once
// A small RGB raster with the drawing the project's figures need (lines, discs, 5x7 bitmap
// text) and a PNG encoder without dependencies (zlib stream of stored blocks: larger files
// than deflate, but every viewer reads them). For figures made in C++; Python plots stay
// in scripts/.
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::core {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

class Image {
 public:
  // Throws InputError("image", ...) for a size outside 1..16384.
  Image(int width, int height, Rgb background = {255, 255, 255});
  int width() const { return width_; }
  int height() const { return height_; }
  Rgb at(int x, int y) const;                  // (x, y) inside the image
  void set(int x, int y, Rgb c);               // ignored outside the image
  // Line of `thickness` pixels between two points (clipped to the image).
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  void disc(double cx, double cy, double radius, Rgb c);
  void rect(int x0, int y0, int x1, int y1, Rgb c);  // outline, corners inclusive
  // Text in a 5x7 font (printable ASCII; anything else drawn as '?'), top-left at (x, y),
  // each font pixel `scale` x `scale` pixels; 6 * scale pixels per character.
  void text(int x, int y, const std::string& s, Rgb c, int scale = 1);
  static int text_width(const std::string& s, int scale = 1) { return int(s.size()) * 6 * scale; }
  static int text_height(int scale = 1) { return 7 * scale; }
  const std::vector<uint8_t>& pixels() const { return rgb_; }  // row-major RGB

 private:
  int width_, height_;
  std::vector<uint8_t> rgb_;
};

// The image as a PNG file (8-bit RGB, no interlace).
std::vector<uint8_t> encode_png(const Image& image);
// Writes encode_png(image) atomically.
void write_png(const std::string& path, const Image& image);

// CRC-32 (PNG, zlib polynomial) and Adler-32 of a byte run, exposed for tests.
uint32_t crc32(const uint8_t* data, size_t n, uint32_t crc = 0);
uint32_t adler32(const uint8_t* data, size_t n);

}  // namespace fingertrack::core
