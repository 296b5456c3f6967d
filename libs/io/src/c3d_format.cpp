#include "c3d_format.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

namespace fingertrack::io {

const char* to_string(C3dProcessor p) {
  switch (p) {
    case C3dProcessor::kIntel: return "Intel";
    case C3dProcessor::kDec: return "DEC";
    case C3dProcessor::kMips: return "MIPS";
  }
  return "?";
}

bool c3d_decode_float(const uint8_t* b, C3dProcessor p, float* value) {
  uint32_t bits = 0;
  switch (p) {
    case C3dProcessor::kIntel:
      bits = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
      std::memcpy(value, &bits, 4);
      return true;
    case C3dProcessor::kMips:
      bits = uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24;
      std::memcpy(value, &bits, 4);
      return true;
    case C3dProcessor::kDec: {
      // VAX F-float: two little-endian 16-bit words, the first holding sign, 8-bit
      // exponent (bias 128) and the high fraction; value = 0.1f * 2^(e - 128) with a hidden
      // leading bit. The same bit pattern read as IEEE after swapping the words is 4x the
      // value; decoding from the fields keeps e = 0 (zero) and e = 255 (no Inf on VAX) right.
      const uint32_t hi = uint32_t(b[0]) | uint32_t(b[1]) << 8;
      const uint32_t lo = uint32_t(b[2]) | uint32_t(b[3]) << 8;
      bits = hi << 16 | lo;
      const bool negative = (bits >> 31) != 0;
      const int e = int((bits >> 23) & 0xffu);
      const uint32_t f = bits & 0x7fffffu;
      if (e == 0) {
        *value = 0.0f;
        return !negative;  // sign with zero exponent is the VAX "reserved operand"
      }
      const double v = std::ldexp(double(f | 0x800000u), e - 152);
      *value = float(negative ? -v : v);
      return true;
    }
  }
  return false;
}

void c3d_encode_float(float value, C3dProcessor p, uint8_t* b) {
  uint32_t bits = 0;
  if (p == C3dProcessor::kDec) {
    if (value != 0.0f && std::isfinite(value)) {
      int e2 = 0;
      const double m = std::frexp(std::fabs(double(value)), &e2);  // m in [0.5, 1)
      const int e = e2 + 128;
      if (e > 255) {
        bits = 0x7fffffffu;  // saturate to the largest VAX magnitude
      } else if (e > 0) {
        const uint32_t mant = uint32_t(std::ldexp(m, 24)) & 0x7fffffu;
        bits = uint32_t(e) << 23 | mant;
      }
      if (bits != 0 && value < 0) bits |= 0x80000000u;
    }
    const uint32_t hi = bits >> 16, lo = bits & 0xffffu;
    b[0] = uint8_t(hi & 0xff);
    b[1] = uint8_t(hi >> 8);
    b[2] = uint8_t(lo & 0xff);
    b[3] = uint8_t(lo >> 8);
    return;
  }
  std::memcpy(&bits, &value, 4);
  if (p == C3dProcessor::kMips) {
    for (int i = 0; i < 4; ++i) b[i] = uint8_t(bits >> (24 - 8 * i));
  } else {
    for (int i = 0; i < 4; ++i) b[i] = uint8_t(bits >> (8 * i));
  }
}

int16_t c3d_decode_int16(const uint8_t* b, C3dProcessor p) {
  const uint16_t u = p == C3dProcessor::kMips ? uint16_t(b[0] << 8 | b[1])
                                              : uint16_t(b[1] << 8 | b[0]);
  return int16_t(u);
}

void c3d_encode_int16(int16_t value, C3dProcessor p, uint8_t* b) {
  const uint16_t u = uint16_t(value);
  if (p == C3dProcessor::kMips) {
    b[0] = uint8_t(u >> 8);
    b[1] = uint8_t(u & 0xff);
  } else {
    b[0] = uint8_t(u & 0xff);
    b[1] = uint8_t(u >> 8);
  }
}

namespace c3d {

void Bytes::fail(size_t offset, const std::string& message) const {
  throw core::InputError(source_, "byte " + std::to_string(offset) + ": " + message);
}

void Bytes::require(size_t offset, size_t n, const std::string& what) const {
  if (offset > size_ || n > size_ - offset) {
    fail(offset, "expected " + what + " (" + std::to_string(n) + " bytes) but the file ends at " +
                     std::to_string(size_) + " bytes (truncated?)");
  }
}

uint8_t Bytes::u8(size_t offset, const char* what) const {
  require(offset, 1, what);
  return data_[offset];
}

int16_t Bytes::i16(size_t offset, const char* what) const {
  require(offset, 2, what);
  return c3d_decode_int16(data_ + offset, proc_);
}

float Bytes::f32(size_t offset, const char* what) const {
  require(offset, 4, what);
  float v = 0.0f;
  if (!c3d_decode_float(data_ + offset, proc_, &v))
    fail(offset, std::string("expected ") + what + " but found a DEC reserved operand");
  return v;
}

std::string upper_trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && (std::isspace(static_cast<unsigned char>(s[b])) || s[b] == '\0')) ++b;
  while (e > b && (std::isspace(static_cast<unsigned char>(s[e - 1])) || s[e - 1] == '\0')) --e;
  std::string out = s.substr(b, e - b);
  for (char& c : out) c = char(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

size_t Parameter::count() const {
  size_t n = 1;
  for (int d : dims) n *= size_t(d);
  return n;
}

const Parameter* ParameterTable::find(const std::string& group, const std::string& name) const {
  for (const Parameter& p : params)
    if (p.group == group && p.name == name) return &p;
  return nullptr;
}

ParameterTable parse_parameters(const Bytes& bytes, size_t begin, size_t end) {
  struct Raw {
    int group_id;
    Parameter p;
  };
  std::vector<std::pair<int, std::string>> groups;  // id -> name
  std::vector<Raw> raws;
  size_t pos = begin;
  auto section_check = [&](size_t off, size_t n, const std::string& what) {
    bytes.require(off, n, what);
    if (off + n > end) {
      bytes.fail(off, "expected " + what + " inside the parameter section, which ends at byte " +
                          std::to_string(end));
    }
  };
  while (pos < end) {
    section_check(pos, 2, "a parameter record header (name length, group id)");
    const int name_len = std::abs(int(bytes.i8(pos, "name length")));  // < 0: locked
    if (name_len == 0) break;  // end of the parameter section
    const int id = bytes.i8(pos + 1, "group id");
    if (id == 0) bytes.fail(pos + 1, "group id 0; expected a non-zero group / parameter id");
    section_check(pos + 2, size_t(name_len) + 2, "a parameter name and next-record offset");
    const std::string name =
        upper_trim(std::string(reinterpret_cast<const char*>(bytes.data() + pos + 2), name_len));
    const size_t off_pos = pos + 2 + size_t(name_len);
    const uint16_t next = bytes.u16(off_pos, "next-record offset");
    size_t body = off_pos + 2;
    if (id < 0) {
      groups.emplace_back(-id, name);
    } else {
      Raw r;
      r.group_id = id;
      r.p.name = name;
      r.p.record_offset = pos;
      section_check(body, 2, "parameter '" + name + "' type and dimension count");
      r.p.type = bytes.i8(body, "parameter type");
      const int ndims = bytes.u8(body + 1, "dimension count");
      if (r.p.type != -1 && r.p.type != 1 && r.p.type != 2 && r.p.type != 4)
        bytes.fail(body, "parameter '" + name + "' has type " + std::to_string(r.p.type) +
                             "; expected -1 (char), 1 (byte), 2 (int16) or 4 (float)");
      if (ndims > 7)
        bytes.fail(body + 1, "parameter '" + name + "' has " + std::to_string(ndims) +
                                 " dimensions; expected at most 7");
      section_check(body + 2, size_t(ndims), "parameter '" + name + "' dimensions");
      size_t n = 1;
      for (int d = 0; d < ndims; ++d) {
        const int dim = bytes.u8(body + 2 + size_t(d), "dimension");
        r.p.dims.push_back(dim);
        n *= size_t(dim);  // at most 255^7: fits in 64 bits
      }
      r.p.data_offset = body + 2 + size_t(ndims);
      r.p.data_size = n * size_t(std::abs(r.p.type));
      if (r.p.data_size > end - std::min(end, r.p.data_offset))
        bytes.fail(r.p.data_offset, "parameter '" + name + "' declares " +
                                        std::to_string(r.p.data_size) +
                                        " data bytes, more than the rest of the parameter section");
      raws.push_back(std::move(r));
    }
    if (next == 0) break;  // last record
    const size_t next_pos = off_pos + next;
    if (next_pos > end)
      bytes.fail(off_pos, "next-record offset points to byte " + std::to_string(next_pos) +
                              ", beyond the end of the parameter section (byte " +
                              std::to_string(end) + ")");
    pos = next_pos;
  }
  ParameterTable table;
  for (Raw& r : raws) {
    for (const auto& g : groups)
      if (g.first == r.group_id) r.p.group = g.second;
    if (r.p.group.empty()) r.p.group = "GROUP" + std::to_string(r.group_id);  // orphan
    table.params.push_back(std::move(r.p));
  }
  return table;
}

double param_number(const Bytes& bytes, const Parameter& p, size_t index, bool as_unsigned) {
  const std::string what = p.group + ":" + p.name;
  if (p.type == -1)
    bytes.fail(p.record_offset, "parameter " + what + " is text; expected a number");
  if (index >= p.count())
    bytes.fail(p.record_offset, "parameter " + what + " has " + std::to_string(p.count()) +
                                    " values; expected at least " + std::to_string(index + 1));
  const size_t off = p.data_offset + index * size_t(p.type);
  switch (p.type) {
    case 1: return as_unsigned ? double(bytes.u8(off, "byte value")) : double(bytes.i8(off, "byte"));
    case 2:
      return as_unsigned ? double(bytes.u16(off, "int16 value")) : double(bytes.i16(off, "int16"));
    default: {
      const float v = bytes.f32(off, "float value");
      if (!std::isfinite(v)) bytes.fail(off, "parameter " + what + " is not a finite number");
      return double(v);
    }
  }
}

std::vector<std::string> param_strings(const Bytes& bytes, const Parameter& p) {
  const std::string what = p.group + ":" + p.name;
  if (p.type != -1)
    bytes.fail(p.record_offset, "parameter " + what + " is numeric; expected text");
  // A scalar char parameter (no dimensions) is a one-character string.
  const size_t len = p.dims.empty() ? 1 : size_t(p.dims[0]);
  size_t n = 1;
  for (size_t d = 1; d < p.dims.size(); ++d) n *= size_t(p.dims[d]);
  // Zero-length strings occupy no bytes, so the size check below cannot bound their count
  // (up to 255^6): such a parameter holds no text at all.
  if (len == 0) return {};
  bytes.require(p.data_offset, len * n, "the text of parameter " + what);
  std::vector<std::string> out;
  for (size_t i = 0; i < n; ++i) {
    std::string s(reinterpret_cast<const char*>(bytes.data() + p.data_offset + i * len), len);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    size_t b = 0;
    while (b < s.size() && s[b] == ' ') ++b;
    out.push_back(s.substr(b));
  }
  return out;
}

}  // namespace c3d
}  // namespace fingertrack::io
