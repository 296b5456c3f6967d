#pragma once
// A minimal zip writer for the zip reader's tests and the fuzz seeds (no gtest, no torch):
// stored entries, CRC-32, and optionally every size and offset in zip64 form.
#include <cstdint>
#include <string>
#include <vector>

#include "../../libs/runtime/src/zip_reader.h"

namespace fingertrack::testing {

using runtime::detail::crc32;

struct Item {
  std::string name, data;
  uint16_t method = 0;  // the bytes are written as given; 8 only marks them compressed
};

inline void put16(std::string& s, uint32_t v) {
  s += char(v & 0xFF);
  s += char((v >> 8) & 0xFF);
}
inline void put32(std::string& s, uint32_t v) {
  put16(s, v & 0xFFFF);
  put16(s, v >> 16);
}
inline void put64(std::string& s, uint64_t v) {
  put32(s, uint32_t(v));
  put32(s, uint32_t(v >> 32));
}

// A zip archive; zip64: every size and offset saturated in the 32-bit fields and given in
// zip64 extra fields, and the end records in zip64 form (as large archives have them).
inline std::string make_zip(const std::vector<Item>& items, bool zip64, const std::string& comment = "") {
  std::string out, cd;
  for (const Item& it : items) {
    const uint32_t crc = crc32(reinterpret_cast<const uint8_t*>(it.data.data()), it.data.size());
    const uint64_t offset = out.size();
    std::string x;
    if (zip64) {
      put16(x, 1);
      put16(x, 16);
      put64(x, it.data.size());
      put64(x, it.data.size());
    }
    put32(out, 0x04034b50);
    put16(out, 45);
    put16(out, 0);
    put16(out, it.method);
    put32(out, 0);
    put32(out, crc);
    put32(out, zip64 ? 0xFFFFFFFFu : uint32_t(it.data.size()));
    put32(out, zip64 ? 0xFFFFFFFFu : uint32_t(it.data.size()));
    put16(out, uint32_t(it.name.size()));
    put16(out, uint32_t(x.size()));
    out += it.name + x + it.data;
    std::string cx;
    if (zip64) {
      put16(cx, 1);
      put16(cx, 24);
      put64(cx, it.data.size());
      put64(cx, it.data.size());
      put64(cx, offset);
    }
    put32(cd, 0x02014b50);
    put16(cd, 45);
    put16(cd, 45);
    put16(cd, 0);
    put16(cd, it.method);
    put32(cd, 0);
    put32(cd, crc);
    put32(cd, zip64 ? 0xFFFFFFFFu : uint32_t(it.data.size()));
    put32(cd, zip64 ? 0xFFFFFFFFu : uint32_t(it.data.size()));
    put16(cd, uint32_t(it.name.size()));
    put16(cd, uint32_t(cx.size()));
    put16(cd, 0);
    put16(cd, 0);
    put16(cd, 0);
    put32(cd, 0);
    put32(cd, zip64 ? 0xFFFFFFFFu : uint32_t(offset));
    cd += it.name + cx;
  }
  const uint64_t cd_offset = out.size();
  out += cd;
  if (zip64) {
    const uint64_t rec = out.size();
    put32(out, 0x06064b50);
    put64(out, 44);
    put16(out, 45);
    put16(out, 45);
    put32(out, 0);
    put32(out, 0);
    put64(out, items.size());
    put64(out, items.size());
    put64(out, cd.size());
    put64(out, cd_offset);
    put32(out, 0x07064b50);
    put32(out, 0);
    put64(out, rec);
    put32(out, 1);
  }
  put32(out, 0x06054b50);
  put16(out, 0);
  put16(out, 0);
  put16(out, zip64 ? 0xFFFF : uint32_t(items.size()));
  put16(out, zip64 ? 0xFFFF : uint32_t(items.size()));
  put32(out, zip64 ? 0xFFFFFFFFu : uint32_t(cd.size()));
  put32(out, zip64 ? 0xFFFFFFFFu : uint32_t(cd_offset));
  put16(out, uint32_t(comment.size()));
  out += comment;
  return out;
}

}  // namespace fingertrack::testing
