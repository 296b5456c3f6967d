#pragma once
// Hand-built C3D files for the reader tests, written without the library's writer or codecs
// so the tests check the reader against the specification, not against itself.
//   Intel: little-endian IEEE; MIPS: big-endian IEEE; DEC: little-endian integers and VAX
//   F-floats, whose bytes are those of the IEEE float 4x the value with its two 16-bit
//   words swapped.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace fingertrack::testing {

enum class Proc { kIntel = 84, kDec = 85, kMips = 86 };

inline void put16(std::vector<uint8_t>& b, size_t off, int v, Proc p) {
  const uint16_t u = uint16_t(v & 0xffff);
  if (p == Proc::kMips) {
    b[off] = uint8_t(u >> 8);
    b[off + 1] = uint8_t(u);
  } else {
    b[off] = uint8_t(u);
    b[off + 1] = uint8_t(u >> 8);
  }
}

inline void put32f(std::vector<uint8_t>& b, size_t off, float v, Proc p) {
  uint8_t le[4];
  const float stored = p == Proc::kDec ? v * 4.0f : v;
  uint32_t bits;
  std::memcpy(&bits, &stored, 4);
  for (int i = 0; i < 4; ++i) le[i] = uint8_t(bits >> (8 * i));
  if (p == Proc::kIntel) {
    for (int i = 0; i < 4; ++i) b[off + size_t(i)] = le[i];
  } else if (p == Proc::kMips) {
    for (int i = 0; i < 4; ++i) b[off + size_t(i)] = le[3 - i];
  } else {  // DEC: high word (sign, exponent) first, each word little-endian
    b[off] = le[2];
    b[off + 1] = le[3];
    b[off + 2] = le[0];
    b[off + 3] = le[1];
  }
}

struct TestParameter {
  std::string group, name;
  int type = 2;            // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::vector<double> numbers;       // numeric data
  std::vector<std::string> strings;  // char data (padded to dims[0])
};

struct C3dBuilder {
  Proc proc = Proc::kIntel;
  bool float_storage = true;
  float scale = 0.1f;        // magnitude; the sign follows float_storage
  float rate = 100.0f;
  std::string units = "mm";  // "" = no POINT:UNITS
  std::vector<std::string> point_units;  // non-empty: POINT:UNITS with these entries instead
  std::vector<std::string> labels;
  int frames = 0;
  // Per frame, per point: X, Y, Z in file units and the residual word (as a number; for
  // integer storage it is stored as int16).
  std::vector<std::array<double, 4>> samples;  // [frames * points]
  int analog_channels = 0;
  int analog_samples_per_frame = 0;  // per channel
  double analog_fill = 1234.0;
  bool groups_after_parameters = false;  // "groups in any order"
  int extra_parameter_bytes = 0;         // a filler parameter to grow the section
  int header_data_start = -1;            // override header word 9 (-1: correct value)
  int parameter_data_start = -1;         // override POINT:DATA_START (-1: correct; -2: omit)
  int header_last_frame = -1;            // override header word 5
  std::vector<TestParameter> extra;      // added to the POINT group or others
  int labels_written = -1;               // labels put in POINT:LABELS* (-1: all)

  int points() const { return int(labels.size()); }

  std::vector<uint8_t> build() const {
    std::vector<TestParameter> params;
    auto num = [&](const std::string& g, const std::string& n, int type, std::vector<double> v,
                   std::vector<int> dims = {}) {
      TestParameter p;
      p.group = g;
      p.name = n;
      p.type = type;
      p.numbers = std::move(v);
      p.dims = std::move(dims);
      params.push_back(p);
    };
    auto str = [&](const std::string& g, const std::string& n, std::vector<std::string> v, int len) {
      TestParameter p;
      p.group = g;
      p.name = n;
      p.type = -1;
      p.strings = std::move(v);
      p.dims = {len, int(p.strings.size())};
      params.push_back(p);
    };
    const float signed_scale = float_storage ? -scale : scale;
    num("POINT", "USED", 2, {double(points())});
    num("POINT", "SCALE", 4, {signed_scale});
    num("POINT", "RATE", 4, {rate});
    if (parameter_data_start != -2) num("POINT", "DATA_START", 2, {0});  // patched below
    num("POINT", "FRAMES", 2, {double(frames)});
    if (!point_units.empty()) {
      str("POINT", "UNITS", point_units, 4);
    } else if (!units.empty()) {
      TestParameter u;
      u.group = "POINT";
      u.name = "UNITS";
      u.type = -1;
      u.strings = {units};
      u.dims = {int(units.size())};
      params.push_back(u);
    }
    const int nlabels = labels_written >= 0 ? labels_written : points();
    for (int first = 0, k = 1; first < nlabels; first += 255, ++k) {
      std::vector<std::string> chunk;
      for (int i = first; i < std::min(nlabels, first + 255); ++i) chunk.push_back(labels[size_t(i)]);
      str("POINT", k == 1 ? "LABELS" : "LABELS" + std::to_string(k), chunk, 8);
    }
    num("ANALOG", "USED", 2, {double(analog_channels)});
    num("ANALOG", "RATE", 4, {double(rate) * analog_samples_per_frame});
    if (extra_parameter_bytes > 0) {
      const int k = (extra_parameter_bytes + 249) / 250;
      num("ANALOG", "FILLER", 1, std::vector<double>(size_t(250 * k), 7.0), {250, k});
    }
    for (const TestParameter& p : extra) params.push_back(p);

    // Parameter section records.
    const std::vector<std::string> groups = {"POINT", "ANALOG", "TRIAL"};
    std::vector<uint8_t> sec = {1, 0x50, 0, uint8_t(proc)};
    size_t data_start_value = 0;
    auto record = [&](int id, const std::string& name, const std::vector<uint8_t>& rest) {
      sec.push_back(uint8_t(name.size()));
      sec.push_back(uint8_t(int8_t(id)));
      sec.insert(sec.end(), name.begin(), name.end());
      const size_t off = sec.size();
      sec.resize(sec.size() + 2);
      put16(sec, off, int(2 + rest.size()), proc);
      sec.insert(sec.end(), rest.begin(), rest.end());
      return off + 2;  // start of rest
    };
    auto write_groups = [&]() {
      for (size_t g = 0; g < groups.size(); ++g) {
        std::vector<uint8_t> rest = {4, 't', 'e', 's', 't'};
        record(-int(g + 1), groups[g], rest);
      }
    };
    if (!groups_after_parameters) write_groups();
    for (const TestParameter& p : params) {
      int gid = 0;
      for (size_t g = 0; g < groups.size(); ++g)
        if (groups[g] == p.group) gid = int(g + 1);
      std::vector<uint8_t> rest = {uint8_t(int8_t(p.type)), uint8_t(p.dims.size())};
      for (int d : p.dims) rest.push_back(uint8_t(d));
      const size_t data_at = rest.size();
      if (p.type == -1) {
        const size_t len = p.dims.empty() ? 1 : size_t(p.dims[0]);
        for (const std::string& s : p.strings) {
          std::string padded = s;
          padded.resize(len, ' ');
          rest.insert(rest.end(), padded.begin(), padded.end());
        }
      } else {
        for (double v : p.numbers) {
          const size_t o = rest.size();
          rest.resize(o + size_t(p.type));
          if (p.type == 1) rest[o] = uint8_t(int(v));
          else if (p.type == 2) put16(rest, o, int(v), proc);
          else put32f(rest, o, float(v), proc);
        }
      }
      rest.push_back(0);  // description length
      const size_t at = record(gid, p.name, rest);
      if (p.group == "POINT" && p.name == "DATA_START") data_start_value = at + data_at;
    }
    if (groups_after_parameters) write_groups();
    // Last record: the offset of the final record is set to 0.
    sec.push_back(0);
    sec.push_back(0);
    const size_t blocks = (sec.size() + 511) / 512;
    sec.resize(blocks * 512, 0);
    sec[2] = uint8_t(blocks);
    const int data_block = 2 + int(blocks);
    if (data_start_value)
      put16(sec, data_start_value,
            parameter_data_start >= 0 ? parameter_data_start : data_block, proc);

    std::vector<uint8_t> file(512, 0);
    file[0] = 2;
    file[1] = 0x50;
    put16(file, 2, points(), proc);
    const int64_t analog = int64_t(analog_channels) * analog_samples_per_frame;
    put16(file, 4, int(analog & 0xffff), proc);  // header word 3 is 16 bits
    put16(file, 6, 1, proc);
    put16(file, 8, header_last_frame >= 0 ? header_last_frame : frames, proc);
    put32f(file, 12, signed_scale, proc);
    put16(file, 16, header_data_start >= 0 ? header_data_start : data_block, proc);
    put16(file, 18, analog_samples_per_frame, proc);
    put32f(file, 20, rate, proc);
    file.insert(file.end(), sec.begin(), sec.end());

    const size_t elem = float_storage ? 4 : 2;
    for (int t = 0; t < frames; ++t) {
      for (int m = 0; m < points(); ++m) {
        const auto& s = samples[size_t(t * points() + m)];
        const size_t off = file.size();
        file.resize(off + 4 * elem);
        for (int k = 0; k < 4; ++k) {
          if (float_storage) put32f(file, off + size_t(k) * 4, float(s[size_t(k)]), proc);
          else put16(file, off + size_t(k) * 2, int(s[size_t(k)]), proc);
        }
      }
      for (int64_t a = 0; a < analog; ++a) {
        const size_t off = file.size();
        file.resize(off + elem);
        if (float_storage) put32f(file, off, float(analog_fill + double(a)), proc);
        else put16(file, off, int(analog_fill) + int(a), proc);
      }
    }
    file.resize((file.size() + 511) / 512 * 512, 0);
    return file;
  }
};

}  // namespace fingertrack::testing
