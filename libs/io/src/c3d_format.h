#pragma once
// Private to the C3D reader: bounds-checked access to the file's bytes in the processor's
// number formats, and the parameter section as a table.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/io/c3d.h"

namespace fingertrack::io::c3d {

constexpr size_t kBlock = 512;

// Every read names what it expected, so a short or corrupt file reports
// "<file>: byte <offset>: <what> ...".
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size, std::string source, C3dProcessor proc)
      : data_(data), size_(size), source_(std::move(source)), proc_(proc) {}

  size_t size() const { return size_; }
  const std::string& source() const { return source_; }
  C3dProcessor processor() const { return proc_; }
  const uint8_t* data() const { return data_; }

  // Throws unless [offset, offset + n) lies inside the buffer.
  void require(size_t offset, size_t n, const std::string& what) const;
  [[noreturn]] void fail(size_t offset, const std::string& message) const;

  uint8_t u8(size_t offset, const char* what) const;
  int8_t i8(size_t offset, const char* what) const { return int8_t(u8(offset, what)); }
  int16_t i16(size_t offset, const char* what) const;
  uint16_t u16(size_t offset, const char* what) const { return uint16_t(i16(offset, what)); }
  // Decoded float; a DEC reserved operand is an InputError.
  float f32(size_t offset, const char* what) const;
  // Unchecked variants for loops whose whole range was checked with require().
  int16_t i16_unchecked(size_t offset) const { return c3d_decode_int16(data_ + offset, proc_); }
  bool f32_unchecked(size_t offset, float* v) const {
    return c3d_decode_float(data_ + offset, proc_, v);
  }

 private:
  const uint8_t* data_;
  size_t size_;
  std::string source_;
  C3dProcessor proc_;
};

// Parameter data types as stored: -1 char, 1 byte, 2 int16, 4 float.
struct Parameter {
  std::string group;   // upper case, trimmed
  std::string name;
  int type = 0;
  std::vector<int> dims;
  size_t record_offset = 0;  // file offset of the parameter record (for messages)
  size_t data_offset = 0;
  size_t data_size = 0;      // bytes
  size_t count() const;      // product of dims (1 for a scalar)
};

struct ParameterTable {
  std::vector<Parameter> params;  // file order, groups resolved
  const Parameter* find(const std::string& group, const std::string& name) const;
};

// Walks the group / parameter records of [begin, end): names, ids, next-record offsets,
// dimensions and data sizes are all checked to stay inside the section.
ParameterTable parse_parameters(const Bytes& bytes, size_t begin, size_t end);

// Element `index` of a numeric parameter (int16 read as unsigned when `as_unsigned`,
// bytes, floats); InputError when the parameter is char or too short.
double param_number(const Bytes& bytes, const Parameter& p, size_t index, bool as_unsigned);
// The strings of a char parameter: dims[0] characters each, dims[1] (or 1) of them,
// trailing blanks and NULs removed.
std::vector<std::string> param_strings(const Bytes& bytes, const Parameter& p);

std::string upper_trim(const std::string& s);

}  // namespace fingertrack::io::c3d
