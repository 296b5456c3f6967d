#include "zip_reader.h"

#include <cstring>
#include <set>

#include "fingertrack/core/error.h"

namespace fingertrack::runtime::detail {
namespace {

constexpr uint32_t kLocalHeader = 0x04034b50, kCentralHeader = 0x02014b50,
                   kEndOfCentralDir = 0x06054b50, kZip64End = 0x06064b50,
                   kZip64Locator = 0x07064b50;
constexpr size_t kEocdSize = 22, kCentralSize = 46, kLocalSize = 30, kZip64LocatorSize = 20,
                 kZip64EndSize = 56;

uint16_t u16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
uint32_t u32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
uint64_t u64(const uint8_t* p) { return uint64_t(u32(p)) | (uint64_t(u32(p + 4)) << 32); }

// [offset, offset + n) lies inside a buffer of `size` bytes (no overflow).
bool fits(uint64_t offset, uint64_t n, size_t size) {
  return offset <= size && n <= size - offset;
}

}  // namespace

// Slicing-by-8 (8 bytes per step through 8 tables): 3-4x the byte-wise loop, which was 14 % of
// creating a tracker from the reference model (perf, ft_load_probe).
uint32_t crc32(const uint8_t* data, size_t n, uint32_t crc) {
  static const auto tables = [] {
    std::vector<uint32_t> t(8 * 256);
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s) t[256 * s + i] = (t[256 * (s - 1) + i] >> 8) ^ t[t[256 * (s - 1) + i] & 0xFF];
    return t;
  }();
  const uint32_t* t = tables.data();
  crc = ~crc;
  for (; n >= 8; n -= 8, data += 8) {
    const uint32_t lo = crc ^ u32(data), hi = u32(data + 4);
    crc = t[7 * 256 + (lo & 0xFF)] ^ t[6 * 256 + ((lo >> 8) & 0xFF)] ^ t[5 * 256 + ((lo >> 16) & 0xFF)] ^
          t[4 * 256 + (lo >> 24)] ^ t[3 * 256 + (hi & 0xFF)] ^ t[2 * 256 + ((hi >> 8) & 0xFF)] ^
          t[256 + ((hi >> 16) & 0xFF)] ^ t[hi >> 24];
  }
  for (; n > 0; --n, ++data) crc = t[(crc ^ *data) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

ZipReader::ZipReader(const uint8_t* data, size_t size, std::string where)
    : data_(data), size_(size), where_(std::move(where)) {
  const std::string& w = where_;
  FT_CHECK_INPUT(data_ != nullptr || size_ == 0, w, "no data");
  FT_CHECK_INPUT(size_ >= kEocdSize, w, "not a zip archive (", size_, " bytes, too short)");
  // The end-of-central-directory record: the last signature whose comment fits the file.
  size_t eocd = size_t(-1);
  const size_t lowest = size_ - kEocdSize > 0xFFFF ? size_ - kEocdSize - 0xFFFF : 0;
  for (size_t p = size_ - kEocdSize + 1; p-- > lowest;) {
    if (u32(data_ + p) == kEndOfCentralDir && u16(data_ + p + 20) <= size_ - p - kEocdSize) {
      eocd = p;
      break;
    }
  }
  FT_CHECK_INPUT(eocd != size_t(-1), w, "not a zip archive (no end-of-central-directory record)");
  const uint8_t* e = data_ + eocd;
  uint64_t disk = u16(e + 4), cd_disk = u16(e + 6), n_disk = u16(e + 8), n_total = u16(e + 10);
  uint64_t cd_size = u32(e + 12), cd_offset = u32(e + 16);
  uint64_t cd_end_limit = eocd;  // the central directory precedes the end records
  const bool need64 = n_disk == 0xFFFF || n_total == 0xFFFF || cd_size == 0xFFFFFFFFu ||
                      cd_offset == 0xFFFFFFFFu;
  if (eocd >= kZip64LocatorSize && u32(e - kZip64LocatorSize) == kZip64Locator) {
    const uint8_t* loc = e - kZip64LocatorSize;
    const uint64_t rec = u64(loc + 8);
    FT_CHECK_INPUT(u32(loc + 4) == 0 && u32(loc + 16) <= 1, w, "multi-disk zip archives are not supported");
    FT_CHECK_INPUT(fits(rec, kZip64EndSize, eocd - kZip64LocatorSize) && u32(data_ + rec) == kZip64End, w,
                   "zip64 end record at byte ", rec, " is missing or outside the archive");
    const uint8_t* z = data_ + rec;
    if (need64) {
      disk = u32(z + 16);
      cd_disk = u32(z + 20);
      n_disk = u64(z + 24);
      n_total = u64(z + 32);
      cd_size = u64(z + 40);
      cd_offset = u64(z + 48);
    }
    cd_end_limit = rec;
  } else {
    FT_CHECK_INPUT(!need64, w, "zip64 archive without its zip64 end record");
  }
  FT_CHECK_INPUT(disk == 0 && cd_disk == 0 && n_disk == n_total, w,
                 "multi-disk zip archives are not supported");
  FT_CHECK_INPUT(fits(cd_offset, cd_size, size_t(cd_end_limit)), w, "central directory (", cd_size,
                 " bytes at ", cd_offset, ") lies outside the archive");
  FT_CHECK_INPUT(n_total <= cd_size / kCentralSize, w, "central directory of ", cd_size,
                 " bytes cannot hold ", n_total, " entries");
  entries_.reserve(size_t(n_total));
  std::set<std::string> names;
  uint64_t p = cd_offset;
  const uint64_t cd_end = cd_offset + cd_size;
  for (uint64_t i = 0; i < n_total; ++i) {
    const std::string at = "zip entry " + std::to_string(i);
    FT_CHECK_INPUT(p <= cd_end && cd_end - p >= kCentralSize && u32(data_ + p) == kCentralHeader, w,
                   at, ": central directory header missing at byte ", p);
    const uint8_t* c = data_ + p;
    const uint16_t n_name = u16(c + 28), n_extra = u16(c + 30), n_comment = u16(c + 32);
    const uint64_t rec_size = kCentralSize + uint64_t(n_name) + n_extra + n_comment;
    FT_CHECK_INPUT(cd_end - p >= rec_size, w, at, ": central directory header overruns the directory");
    ZipEntry z;
    z.flags = u16(c + 8);
    z.method = u16(c + 10);
    z.crc32 = u32(c + 16);
    z.compressed_size = u32(c + 20);
    z.size = u32(c + 24);
    z.local_header_offset = u32(c + 42);
    uint32_t start_disk = u16(c + 34);
    z.name.assign(reinterpret_cast<const char*>(c + kCentralSize), n_name);
    // zip64 extended information: 8-byte values for the saturated fields, in this order.
    const uint8_t* x = c + kCentralSize + n_name;
    const uint8_t* x_end = x + n_extra;
    while (x_end - x >= 4) {
      const uint16_t id = u16(x), len = u16(x + 2);
      FT_CHECK_INPUT(x_end - (x + 4) >= len, w, at, " (", z.name, "): extra field overruns its header");
      if (id == 0x0001) {
        const uint8_t* v = x + 4;
        const uint8_t* v_end = v + len;
        auto take = [&](uint64_t* field) {
          FT_CHECK_INPUT(v_end - v >= 8, w, at, " (", z.name, "): zip64 field too short");
          *field = u64(v);
          v += 8;
        };
        if (z.size == 0xFFFFFFFFu) take(&z.size);
        if (z.compressed_size == 0xFFFFFFFFu) take(&z.compressed_size);
        if (z.local_header_offset == 0xFFFFFFFFu) take(&z.local_header_offset);
        if (start_disk == 0xFFFF) {
          FT_CHECK_INPUT(v_end - v >= 4, w, at, " (", z.name, "): zip64 field too short");
          start_disk = u32(v);
        }
      }
      x += 4 + len;
    }
    FT_CHECK_INPUT(start_disk == 0, w, at, " (", z.name, ") is on another disk");
    FT_CHECK_INPUT(z.local_header_offset < cd_offset, w, at, " (", z.name,
                   "): local header offset ", z.local_header_offset, " is not before the central directory");
    FT_CHECK_INPUT(names.insert(z.name).second, w, "zip entry '", z.name, "' is listed twice");
    entries_.push_back(std::move(z));
    p += rec_size;
  }
  // torch's layout: one top-level folder holds everything.
  if (!entries_.empty()) {
    const std::string& first = entries_.front().name;
    const size_t slash = first.find('/');
    if (slash != std::string::npos && slash > 0) {
      prefix_ = first.substr(0, slash + 1);
      for (const ZipEntry& z : entries_)
        if (z.name.compare(0, prefix_.size(), prefix_) != 0) prefix_.clear();
      if (!prefix_.empty()) prefix_.pop_back();
    }
  }
}

const ZipEntry* ZipReader::find(const std::string& name) const {
  for (const ZipEntry& z : entries_)
    if (z.name == name) return &z;
  return nullptr;
}

const ZipEntry* ZipReader::find_torch_extra(const std::string& name) const {
  if (prefix_.empty()) return nullptr;
  return find(prefix_ + "/extra/" + name);
}

std::string_view ZipReader::read(const ZipEntry& z) const {
  const std::string at = "zip entry '" + z.name + "'";
  FT_CHECK_INPUT((z.flags & 1) == 0, where_, at, " is encrypted");
  FT_CHECK_INPUT(z.method == 0, where_, at, " is compressed (method ", z.method,
                 "); only stored entries are read");
  FT_CHECK_INPUT(z.compressed_size == z.size, where_, at, " is stored but its sizes differ (",
                 z.compressed_size, " vs ", z.size, ")");
  FT_CHECK_INPUT(fits(z.local_header_offset, kLocalSize, size_) &&
                     u32(data_ + z.local_header_offset) == kLocalHeader,
                 where_, at, ": local header missing at byte ", z.local_header_offset);
  const uint8_t* l = data_ + z.local_header_offset;
  const uint64_t n_name = u16(l + 26), n_extra = u16(l + 28);
  FT_CHECK_INPUT(n_name == z.name.size() &&
                     fits(z.local_header_offset + kLocalSize, n_name, size_) &&
                     std::memcmp(l + kLocalSize, z.name.data(), n_name) == 0,
                 where_, at, ": the local header names another entry");
  const uint64_t start = z.local_header_offset + kLocalSize + n_name + n_extra;
  FT_CHECK_INPUT(fits(start, z.size, size_), where_, at, ": ", z.size, " bytes at ", start,
                 " lie outside the archive (", size_, " bytes)");
  const uint8_t* d = data_ + start;
  const uint32_t crc = crc32(d, size_t(z.size));
  FT_CHECK_INPUT(crc == z.crc32, where_, at, " is damaged (CRC-32 ", crc, ", expected ", z.crc32, ")");
  return std::string_view(reinterpret_cast<const char*>(d), size_t(z.size));
}

}  // namespace fingertrack::runtime::detail
