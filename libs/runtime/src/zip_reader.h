#pragma once
// A small, bounds-checked reader of the zip archives torch writes (a TorchScript file is one):
// the central directory (zip64 records included), stored (uncompressed) entries, CRC-32
// checked on every read. Compressed entries are listed but not read: torch stores everything
// except its code/ sources, and the runtime needs none of those. Every offset and size read
// from the file is checked against the buffer before use; any inconsistency is an
// InputError(where, ...) naming it. Private to the runtime (fuzz/fuzz_model_file.cpp runs it).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fingertrack::runtime::detail {

struct ZipEntry {
  std::string name;
  uint16_t method = 0;        // 0 = stored, 8 = deflate, ...
  uint16_t flags = 0;
  uint32_t crc32 = 0;
  uint64_t compressed_size = 0, size = 0;
  uint64_t local_header_offset = 0;
};

class ZipReader {
 public:
  // `data` must outlive the reader; `where` names the archive in errors.
  ZipReader(const uint8_t* data, size_t size, std::string where);

  const std::vector<ZipEntry>& entries() const { return entries_; }
  const ZipEntry* find(const std::string& name) const;  // nullptr when absent
  // The bytes of a stored entry (a view into the buffer), CRC-checked; InputError when the
  // entry is compressed, encrypted or damaged.
  std::string_view read(const ZipEntry& e) const;

  // torch's layout: every entry under one folder "<archive>/"; its extra files (torch.jit.save
  // _extra_files) are "<archive>/extra/<name>". "" when the entries share no folder.
  const std::string& torch_prefix() const { return prefix_; }
  const ZipEntry* find_torch_extra(const std::string& name) const;

 private:
  const uint8_t* data_;
  size_t size_;
  std::string where_;
  std::vector<ZipEntry> entries_;
  std::string prefix_;
};

// CRC-32 (ISO-HDLC, as zip uses), continued from `crc` (0 to start).
uint32_t crc32(const uint8_t* data, size_t n, uint32_t crc = 0);

}  // namespace fingertrack::runtime::detail
