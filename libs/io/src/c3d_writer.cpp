// C3D writer: Intel byte order, one header block, the parameter section from block 2,
// then the data. Frames are assumed evenly spaced at rec.rate_hz (C3D has no time column).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "c3d_format.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/c3d.h"

namespace fingertrack::io {

namespace {

constexpr C3dProcessor kOut = C3dProcessor::kIntel;
constexpr int kLabelsPerParameter = 255;  // dimensions are single bytes

void put_i16(std::vector<uint8_t>& buf, size_t off, int value) {
  c3d_encode_int16(int16_t(uint16_t(value & 0xffff)), kOut, buf.data() + off);
}
void put_f32(std::vector<uint8_t>& buf, size_t off, float value) {
  c3d_encode_float(value, kOut, buf.data() + off);
}

// Group and parameter records, each pointing at the next; the last one points nowhere.
class ParameterWriter {
 public:
  void group(int id, const std::string& name, const std::string& description) {
    std::vector<uint8_t> rest;
    push_text(rest, description, true);
    record(-id, name, rest);
  }
  // Returns where the first value lands in the finished section, for later patching.
  size_t ints(int group_id, const std::string& name, const std::vector<int>& values) {
    std::vector<uint8_t> rest{uint8_t(2)};
    dims(rest, values.size() == 1 ? std::vector<int>{} : std::vector<int>{int(values.size())});
    const size_t value_in_rest = rest.size();
    for (int v : values) {
      uint8_t b[2];
      c3d_encode_int16(int16_t(uint16_t(v & 0xffff)), kOut, b);
      rest.insert(rest.end(), b, b + 2);
    }
    rest.push_back(0);  // no description
    return 4 + record(group_id, name, rest) + value_in_rest;
  }
  void real(int group_id, const std::string& name, float value) {
    std::vector<uint8_t> rest{uint8_t(4), uint8_t(0)};
    uint8_t b[4];
    c3d_encode_float(value, kOut, b);
    rest.insert(rest.end(), b, b + 4);
    rest.push_back(0);
    record(group_id, name, rest);
  }
  void text(int group_id, const std::string& name, const std::string& value) {
    std::vector<uint8_t> rest{uint8_t(0xff)};  // type -1
    dims(rest, {int(value.size())});
    rest.insert(rest.end(), value.begin(), value.end());
    rest.push_back(0);
    record(group_id, name, rest);
  }
  void strings(int group_id, const std::string& name, const std::vector<std::string>& values) {
    size_t len = 1;
    for (const std::string& s : values) len = std::max(len, s.size());
    std::vector<uint8_t> rest{uint8_t(0xff)};
    dims(rest, {int(len), int(values.size())});
    for (const std::string& s : values) {
      rest.insert(rest.end(), s.begin(), s.end());
      rest.insert(rest.end(), len - s.size(), uint8_t(' '));
    }
    rest.push_back(0);
    record(group_id, name, rest);
  }
  // Closes the chain and pads to whole blocks (4-byte section preamble included).
  std::vector<uint8_t> finish(int* blocks) {
    if (last_offset_ != std::string::npos) {
      buf_[last_offset_] = 0;
      buf_[last_offset_ + 1] = 0;
    }
    const size_t total = 4 + buf_.size();
    *blocks = int((total + c3d::kBlock - 1) / c3d::kBlock);
    std::vector<uint8_t> out(size_t(*blocks) * c3d::kBlock, 0);
    out[0] = 1;
    out[1] = 0x50;
    out[2] = uint8_t(*blocks);
    out[3] = uint8_t(kOut);
    std::copy(buf_.begin(), buf_.end(), out.begin() + 4);
    return out;
  }

 private:
  static void dims(std::vector<uint8_t>& rest, const std::vector<int>& d) {
    rest.push_back(uint8_t(d.size()));
    for (int x : d) rest.push_back(uint8_t(x));
  }
  static void push_text(std::vector<uint8_t>& rest, const std::string& s, bool with_length) {
    if (with_length) rest.push_back(uint8_t(s.size()));
    rest.insert(rest.end(), s.begin(), s.end());
  }
  // Appends a record; returns the offset of `rest` in buf_.
  size_t record(int id, const std::string& name, const std::vector<uint8_t>& rest) {
    buf_.push_back(uint8_t(name.size()));
    buf_.push_back(uint8_t(int8_t(id)));
    buf_.insert(buf_.end(), name.begin(), name.end());
    last_offset_ = buf_.size();
    const size_t next = 2 + rest.size();
    FT_ASSERT(next <= 0xffff, "parameter record ", name, " is too long");
    buf_.push_back(uint8_t(next & 0xff));
    buf_.push_back(uint8_t(next >> 8));
    const size_t rest_off = buf_.size();
    buf_.insert(buf_.end(), rest.begin(), rest.end());
    return rest_off;
  }
  std::vector<uint8_t> buf_;
  size_t last_offset_ = std::string::npos;
};

}  // namespace

void C3dWriteOptions::validate() const {
  FT_CHECK_INPUT(units == "mm" || units == "m", "C3dWriteOptions",
                 "units is '", units, "'; expected \"mm\" or \"m\"");
}

std::vector<uint8_t> c3d_to_bytes(const MarkerRecording& rec, const C3dWriteOptions& options,
                                  const std::string& where) {
  options.validate();
  validate_marker_recording(rec, where);
  const int M = rec.num_markers();
  const int64_t T = rec.num_frames();
  FT_CHECK_INPUT(M >= 1, where, "no markers to write; C3D needs at least one point");
  FT_CHECK_INPUT(M <= 32767, where, M, " markers; C3D stores at most 32767 points");
  FT_CHECK_INPUT(T <= int64_t(0xffffffffLL), where, T, " frames; C3D stores at most 2^32 - 1");
  for (const std::string& n : rec.names)
    FT_CHECK_INPUT(n.size() <= 255, where, "marker name '", n.substr(0, 40),
                   "...' is longer than 255 characters, the C3D label limit");
  const double units_per_m = options.units == "mm" ? 1000.0 : 1.0;
  const bool is_float = options.storage == C3dStorage::kFloat;

  double max_abs = 0.0;
  for (size_t i = 0; i < rec.visible.size(); ++i)
    if (rec.visible[i])
      for (int k = 0; k < 3; ++k) max_abs = std::max(max_abs, std::abs(double(rec.p[i * 3 + k])));
  max_abs *= units_per_m;
  FT_CHECK_INPUT(max_abs < 1e38, where, "a coordinate of ", max_abs, " ", options.units,
                 " does not fit a C3D float");
  // The specification asks for a scale fitted to the data (max / 32000), also in float
  // storage where it only scales the residual.
  // Floor at 1e-6 units: tiny coordinates must not underflow the (float) scale to zero.
  double scale = std::max(max_abs / 32000.0, 1e-6);
  if (is_float) scale = -scale;

  ParameterWriter pw;
  pw.group(1, "POINT", "3-D point parameters");
  pw.ints(1, "USED", {M});
  pw.real(1, "SCALE", float(scale));
  pw.real(1, "RATE", float(rec.rate_hz));
  pw.ints(1, "FRAMES", {int(std::min<int64_t>(T, 0xffff))});
  pw.text(1, "UNITS", options.units);
  for (int first = 0, k = 1; first < M; first += kLabelsPerParameter, ++k) {
    const int last = std::min(M, first + kLabelsPerParameter);
    std::vector<std::string> chunk(rec.names.begin() + first, rec.names.begin() + last);
    pw.strings(1, k == 1 ? "LABELS" : "LABELS" + std::to_string(k), chunk);
  }
  // DATA_START is patched below once the section length is known.
  const size_t data_start_value = pw.ints(1, "DATA_START", {0});
  pw.group(2, "ANALOG", "Analog data parameters");
  pw.ints(2, "USED", {0});
  pw.real(2, "RATE", float(rec.rate_hz));
  pw.group(3, "TRIAL", "Trial parameters");
  const int64_t last_frame = T;  // first frame is 1
  pw.ints(3, "ACTUAL_START_FIELD", {1, 0});
  pw.ints(3, "ACTUAL_END_FIELD", {int(last_frame & 0xffff), int((last_frame >> 16) & 0xffff)});
  pw.group(4, "MANUFACTURER", "Writer of the file");
  pw.text(4, "SOFTWARE", "fingertrack");
  int blocks = 0;
  std::vector<uint8_t> params = pw.finish(&blocks);
  FT_CHECK_INPUT(blocks <= 255, where, "the C3D parameter section would need ", blocks,
                 " blocks; at most 255 fit (too many or too long marker names)");
  const int data_block = 2 + blocks;

  put_i16(params, data_start_value, data_block);

  std::vector<uint8_t> header(c3d::kBlock, 0);
  header[0] = 2;
  header[1] = 0x50;
  put_i16(header, 2, M);
  put_i16(header, 4, 0);                                   // analog values per frame
  put_i16(header, 6, 1);                                   // first frame
  put_i16(header, 8, int(std::min<int64_t>(T, 0xffff)));   // last frame (saturates)
  put_i16(header, 10, 0);                                  // max interpolation gap
  put_f32(header, 12, float(scale));
  put_i16(header, 16, data_block);
  put_i16(header, 18, 0);                                  // analog samples per frame
  put_f32(header, 20, float(rec.rate_hz));

  const size_t elem = is_float ? 4 : 2;
  const size_t frame_bytes = size_t(M) * 4 * elem;
  const size_t data_bytes = size_t(T) * frame_bytes;
  const size_t padded = (data_bytes + c3d::kBlock - 1) / c3d::kBlock * c3d::kBlock;
  const size_t data_off = header.size() + params.size();
  std::vector<uint8_t> out(data_off + padded, 0);
  std::copy(header.begin(), header.end(), out.begin());
  std::copy(params.begin(), params.end(), out.begin() + std::ptrdiff_t(header.size()));
  for (int64_t t = 0; t < T; ++t) {
    for (int m = 0; m < M; ++m) {
      const size_t off = data_off + size_t(t) * frame_bytes + size_t(m) * 4 * elem;
      const size_t i = size_t(t) * size_t(M) + size_t(m);
      const bool vis = rec.visible[i] != 0;
      for (int k = 0; k < 3; ++k) {
        const double x = vis ? double(rec.p[i * 3 + k]) * units_per_m : 0.0;
        if (is_float) {
          put_f32(out, off + size_t(k) * 4, float(x));
        } else {
          const double q = std::clamp(std::round(x / scale), -32767.0, 32767.0);
          put_i16(out, off + size_t(k) * 2, int(q));
        }
      }
      // Residual word: -1 marks an invalid point; 0 a valid one of unknown residual.
      if (is_float) put_f32(out, off + 12, vis ? 0.0f : -1.0f);
      else put_i16(out, off + 6, vis ? 0 : -1);
    }
  }
  return out;
}

void write_c3d(const std::string& path, const MarkerRecording& rec, const C3dWriteOptions& options) {
  const std::vector<uint8_t> bytes = c3d_to_bytes(rec, options, path);
  core::AtomicOutput out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    if (!f) throw core::InputError(path, "cannot open for writing");
    f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    f.flush();
    if (!f) throw core::InputError(path, "write failed (disk full?)");
  }
  out.commit();
}

}  // namespace fingertrack::io
