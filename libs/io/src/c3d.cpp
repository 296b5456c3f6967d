// C3D reader. Layout (c3d.org): block 1 is the header; the parameter section starts at the
// block named by header byte 0 (its 4-byte preamble holds the block count and processor
// type); the data section starts at POINT:DATA_START / header word 9 and holds, per frame,
// the points (X, Y, Z, residual word) followed by the frame's analog samples.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>

#include "c3d_format.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/c3d.h"

namespace fingertrack::io {

using c3d::Bytes;
using c3d::kBlock;
using c3d::Parameter;
using c3d::ParameterTable;

namespace {

// Header word n (1-based, as the specification numbers them) is at byte 2 * (n - 1).
constexpr size_t word(int n) { return size_t(2 * (n - 1)); }

double units_to_metres(const std::string& units_upper) {
  if (units_upper == "MM") return 1e-3;
  if (units_upper == "CM") return 1e-2;
  if (units_upper == "M") return 1.0;
  return 0.0;
}

struct Layout {
  int64_t frames = 0;
  int64_t first_frame = 1;
  int points = 0;
  int64_t analog_values = 0;  // samples of all channels per 3D frame
  bool is_float = false;
  double scale = 0.0;
  size_t data_start = 0;      // byte offset
  size_t frame_bytes = 0;
};

// Frame count: the 16-bit header (last - first + 1), extended by TRIAL:ACTUAL_*_FIELD
// (two 16-bit words, low first) or a float POINT:FRAMES when the header saturates.
void frame_range(const Bytes& b, const ParameterTable& t, Layout* L) {
  const uint16_t first = b.u16(word(4), "header word 4 (first frame)");
  const uint16_t last = b.u16(word(5), "header word 5 (last frame)");
  L->first_frame = first;
  L->frames = last >= first ? int64_t(last) - first + 1 : 0;
  if (last != 0xffff) return;
  const Parameter* ts = t.find("TRIAL", "ACTUAL_START_FIELD");
  const Parameter* te = t.find("TRIAL", "ACTUAL_END_FIELD");
  if (ts && te && ts->type == 2 && te->type == 2 && ts->count() >= 2 && te->count() >= 2) {
    const int64_t s = int64_t(c3d::param_number(b, *ts, 0, true)) +
                      (int64_t(c3d::param_number(b, *ts, 1, true)) << 16);
    const int64_t e = int64_t(c3d::param_number(b, *te, 0, true)) +
                      (int64_t(c3d::param_number(b, *te, 1, true)) << 16);
    if (e >= s) {
      L->first_frame = s;
      L->frames = e - s + 1;
      return;
    }
  }
  const Parameter* pf = t.find("POINT", "FRAMES");
  if (pf && pf->type == 4 && pf->count() >= 1) {
    const double n = c3d::param_number(b, *pf, 0, false);
    if (n > double(L->frames) && n < 4.3e9) L->frames = int64_t(n);
  }
}

std::vector<std::string> point_labels(const Bytes& b, const ParameterTable& t, int points) {
  std::vector<std::string> labels;
  for (int k = 1; int(labels.size()) < points; ++k) {
    const Parameter* p = t.find("POINT", k == 1 ? "LABELS" : "LABELS" + std::to_string(k));
    if (!p) break;
    for (std::string& s : c3d::param_strings(b, *p)) labels.push_back(std::move(s));
  }
  std::vector<std::string> names(static_cast<size_t>(points));
  std::set<std::string> seen;
  int renamed = 0;
  for (int i = 0; i < points; ++i) {
    std::string n = size_t(i) < labels.size() ? labels[size_t(i)] : std::string();
    if (n.empty()) n = "POINT" + std::to_string(i + 1);
    if (!seen.insert(n).second) {
      // Real files do repeat labels (unlabeled "*" trajectories); keep them apart.
      int k = 2;
      while (!seen.insert(n + "#" + std::to_string(k)).second) ++k;
      n += "#" + std::to_string(k);
      ++renamed;
    }
    names[size_t(i)] = n;
  }
  if (renamed > 0) core::log_warn(b.source(), ": ", renamed, " repeated point labels renamed with #k");
  if (int(labels.size()) < points)
    core::log_warn(b.source(), ": POINT:LABELS names ", labels.size(), " of ", points,
             " points; the others are called POINT<n>");
  return names;
}

void read_points(const Bytes& b, const Layout& L, const C3dReadOptions& opt, C3dRecording* out) {
  MarkerRecording& rec = out->markers;
  C3dInfo& info = out->info;
  const size_t M = size_t(L.points);
  const size_t elem = L.is_float ? 4 : 2;
  const double mpu = info.metres_per_unit;
  const double abs_scale = std::abs(L.scale);
  rec.resize(L.frames);
  info.residual_m.assign(size_t(L.frames) * M, std::numeric_limits<float>::quiet_NaN());
  info.camera_mask.assign(size_t(L.frames) * M, 0);
  static const char* kAxis[4] = {"X", "Y", "Z", "residual word"};
  auto bad_value = [&](size_t off, int64_t t, size_t m, int k, const char* what) {
    b.fail(off, std::string("frame ") + std::to_string(L.first_frame + t) + " point '" +
                    rec.names[m] + "' " + kAxis[k] + ": " + what);
  };
  for (int64_t t = 0; t < L.frames; ++t) {
    const size_t frame_off = L.data_start + size_t(t) * L.frame_bytes;
    for (size_t m = 0; m < M; ++m) {
      const size_t off = frame_off + m * 4 * elem;
      double v[4];
      if (L.is_float) {
        for (int k = 0; k < 4; ++k) {
          float f = 0.0f;
          if (!b.f32_unchecked(off + size_t(k) * 4, &f))
            bad_value(off + size_t(k) * 4, t, m, k, "DEC reserved operand; expected a number");
          v[k] = f;
        }
        if (!std::isfinite(v[3])) bad_value(off + 12, t, m, 3, "not finite; expected a number");
      } else {
        for (int k = 0; k < 4; ++k) v[k] = b.i16_unchecked(off + size_t(k) * 2);
      }
      bool valid = v[3] >= 0;
      if (valid && opt.zero_is_missing && v[0] == 0 && v[1] == 0 && v[2] == 0) valid = false;
      const size_t i = size_t(t) * M + m;
      if (!valid) {
        ++info.invalid_points;
        continue;  // coordinates of an invalid point carry no meaning
      }
      Eigen::Vector3f p;
      for (int k = 0; k < 3; ++k) {
        const double x = (L.is_float ? v[k] : v[k] * L.scale) * mpu;
        if (!std::isfinite(x) || std::abs(x) > 3e38)
          bad_value(off + size_t(k) * elem, t, m, k,
                    L.is_float ? "not finite; expected a coordinate"
                               : "scaled by POINT:SCALE it is not a finite coordinate");
        p[k] = float(x);
      }
      rec.set(t, int(m), p);
      // The residual word as a 16-bit integer: high byte camera mask, low byte residual
      // in units of |POINT:SCALE| (float storage stores the same integer as a float).
      const int w = int(std::min(v[3], 32767.0));
      info.residual_m[i] = float((w & 0xff) * abs_scale * mpu);
      info.camera_mask[i] = uint8_t((w >> 8) & 0x7f);
    }
  }
}

// Where the parameter section lies, from the header's pointer and its own preamble.
struct ParameterSection {
  int first_block = 0, blocks = 0, processor = 0;
  size_t start = 0, end = 0;  // bytes
};

ParameterSection locate_parameters(const uint8_t* data, size_t size, const std::string& source) {
  const Bytes probe(data, size, source, C3dProcessor::kIntel);
  probe.require(0, kBlock, "the 512-byte C3D header block");
  const int param_block = probe.u8(0, "parameter block pointer");
  const int key = probe.u8(1, "header key");
  if (key != 0x50)
    probe.fail(1, "header key is " + std::to_string(key) + "; expected 80 (0x50): not a C3D file");
  if (param_block < 2)
    probe.fail(0, "parameter section at block " + std::to_string(param_block) +
                      "; expected block 2 or later");
  const size_t pstart = size_t(param_block - 1) * kBlock;
  if (pstart + 4 > size)
    probe.fail(0, "the header points the parameter section to block " +
                      std::to_string(param_block) + " (byte " + std::to_string(pstart) +
                      "), outside the file (" + std::to_string(size) + " bytes)");
  const int nblocks = probe.u8(pstart + 2, "parameter block count");
  const int ptype = probe.u8(pstart + 3, "processor type");
  if (ptype < 84 || ptype > 86)
    probe.fail(pstart + 3, "processor type " + std::to_string(ptype) +
                               "; expected 84 (Intel), 85 (DEC) or 86 (MIPS)");
  if (nblocks == 0) probe.fail(pstart + 2, "the parameter section has 0 blocks; expected >= 1");
  const size_t pend = pstart + size_t(nblocks) * kBlock;
  if (pend > size)
    probe.fail(pstart + 2, "the parameter section declares " + std::to_string(nblocks) +
                               " blocks (bytes " + std::to_string(pstart) + " to " +
                               std::to_string(pend) + "), beyond the end of the file (" +
                               std::to_string(size) + " bytes)");
  return {param_block, nblocks, ptype, pstart, pend};
}

// Point count and scale (the scale's sign tells float storage).
void point_format(const Bytes& b, const ParameterTable& table, Layout* out, C3dInfo* info_out) {
  Layout& L = *out;
  C3dInfo& info = *info_out;
  L.points = b.u16(word(2), "header word 2 (point count)");
  if (const Parameter* p = table.find("POINT", "USED")) {
    const int used = int(c3d::param_number(b, *p, 0, true));
    if (used != L.points)
      b.fail(p->record_offset, "POINT:USED is " + std::to_string(used) + " but header word 2 says " +
                                   std::to_string(L.points) + " points; expected them to agree");
  }
  if (L.points == 0) b.fail(word(2), "the file holds no 3D points (point count 0)");
  info.num_points = L.points;

  L.scale = b.f32(word(7), "header words 7-8 (POINT:SCALE)");
  if (const Parameter* p = table.find("POINT", "SCALE")) L.scale = c3d::param_number(b, *p, 0, false);
  if (!std::isfinite(L.scale) || L.scale == 0.0)
    b.fail(word(7), "POINT:SCALE is " + std::to_string(L.scale) + "; expected a non-zero number");
  L.is_float = L.scale < 0;
  info.point_scale = L.scale;
  info.float_storage = L.is_float;
}

double point_rate(const Bytes& b, const ParameterTable& table) {
  double rate = b.f32(word(11), "header words 11-12 (frame rate)");
  if (const Parameter* p = table.find("POINT", "RATE")) rate = c3d::param_number(b, *p, 0, false);
  if (!std::isfinite(rate) || rate < 1e-6 || rate > 1e7)
    b.fail(word(11), "POINT:RATE is " + std::to_string(rate) + "; expected a positive frame rate");
  return rate;
}

void point_units(const Bytes& b, const ParameterTable& table, C3dInfo* info_out) {
  C3dInfo& info = *info_out;
  info.units = "mm";
  info.units_assumed = true;
  if (const Parameter* p = table.find("POINT", "UNITS")) {
    // One entry, or (Optotrak and others) one per point: then every non-blank entry must
    // name the same unit, as the points share one scale.
    const std::vector<std::string> u = c3d::param_strings(b, *p);
    for (size_t i = 0; i < u.size(); ++i) {
      if (c3d::upper_trim(u[i]).empty()) continue;
      if (info.units_assumed) {
        info.units = u[i];
        info.units_assumed = false;
      } else if (c3d::upper_trim(u[i]) != c3d::upper_trim(info.units)) {
        b.fail(p->record_offset, "POINT:UNITS entry " + std::to_string(i + 1) + " is '" + u[i] +
                                     "' but an earlier one is '" + info.units +
                                     "'; expected one unit for all points");
      }
    }
  }
  info.metres_per_unit = units_to_metres(c3d::upper_trim(info.units));
  if (info.metres_per_unit == 0.0)
    b.fail(table.find("POINT", "UNITS")->record_offset,
           "POINT:UNITS is '" + info.units + "'; expected mm, cm or m");
}

void analog_format(const Bytes& b, const ParameterTable& table, const std::string& source, Layout* out,
                   C3dInfo* info_out) {
  Layout& L = *out;
  C3dInfo& info = *info_out;
  // Analog samples follow each frame's points; only their size matters here.
  const int header_analog_total = b.u16(word(3), "header word 3 (analog values per frame)");
  const int samples_per_channel = b.u16(word(10), "header word 10 (analog samples per frame)");
  L.analog_values = header_analog_total;
  info.analog_samples_per_frame = samples_per_channel;
  info.analog_channels = samples_per_channel > 0 ? header_analog_total / samples_per_channel : 0;
  if (const Parameter* p = table.find("ANALOG", "USED")) {
    info.analog_channels = int(c3d::param_number(b, *p, 0, true));
    const int64_t values = int64_t(info.analog_channels) * samples_per_channel;
    if (values != header_analog_total)
      core::log_warn(source, ": ANALOG:USED (", info.analog_channels, ") x header word 10 (",
               samples_per_channel, ") != header word 3 (", header_analog_total,
               "); using ANALOG:USED x word 10");
    L.analog_values = values;
  }
  if (const Parameter* p = table.find("ANALOG", "RATE"))
    if (p->type != -1 && p->count() >= 1) info.analog_rate_hz = c3d::param_number(b, *p, 0, false);
}

void data_start(const Bytes& b, const ParameterTable& table, const std::string& source,
                const ParameterSection& ps, Layout* out, C3dInfo* info_out) {
  Layout& L = *out;
  C3dInfo& info = *info_out;
  const int param_block = ps.first_block, nblocks = ps.blocks;
  // Data start: header word 9, or POINT:DATA_START when the header's is unusable.
  int data_block = b.u16(word(9), "header word 9 (data start block)");
  const int first_free = param_block + nblocks;
  if (const Parameter* p = table.find("POINT", "DATA_START")) {
    const int pblock = int(c3d::param_number(b, *p, 0, true));
    if (data_block < first_free && pblock >= first_free) data_block = pblock;
    else if (pblock != data_block)
      core::log_warn(source, ": POINT:DATA_START (", pblock, ") differs from header word 9 (",
               data_block, "); using ", data_block);
  }
  if (data_block < first_free)
    b.fail(word(9), "the data section starts at block " + std::to_string(data_block) +
                        ", inside the header or parameter section (blocks 1 to " +
                        std::to_string(first_free - 1) + ")");
  info.data_start_block = data_block;
  L.data_start = size_t(data_block - 1) * kBlock;
}

// The frame count, checked against the data the file holds (truncated files are read up
// to their last complete frame unless strict).
void frames_in_file(const Bytes& b, const ParameterTable& table, const std::string& source, size_t size,
                    const C3dReadOptions& options, Layout* out, C3dInfo* info_out) {
  Layout& L = *out;
  C3dInfo& info = *info_out;
  frame_range(b, table, &L);
  info.first_frame = L.first_frame;
  const size_t elem = L.is_float ? 4 : 2;
  L.frame_bytes = (size_t(L.points) * 4 + size_t(L.analog_values)) * elem;
  // Compared by division: frames (32 bits) x frame size (up to ~2^34) can overflow 64 bits.
  const size_t avail = L.data_start > size ? 0 : size - L.data_start;
  const bool fits = L.data_start <= size && uint64_t(L.frames) <= avail / L.frame_bytes;
  const long double need = (long double)L.frames * (long double)L.frame_bytes;
  info.declared_frames = L.frames;
  const int64_t complete = L.data_start <= size ? int64_t(avail / L.frame_bytes) : 0;
  if (!fits && (options.strict || complete == 0))
    b.fail(L.data_start, "expected " + std::to_string(L.frames) + " frames x " +
                             std::to_string(L.frame_bytes) + " bytes (" + std::to_string(L.points) +
                             " points, " + std::to_string(L.analog_values) +
                             " analog values) = " + std::to_string(uint64_t(std::min(need, 1.8e19L))) +
                             " bytes of data, but the file has " + std::to_string(avail) +
                             " bytes from here: the frame count exceeds the file" +
                             (options.strict && complete > 0
                                  ? " (it holds " + std::to_string(complete) +
                                        " complete frames; without strict they are read)"
                                  : std::string()));
  if (!fits) {
    core::log_warn(source, ": the header announces ", L.frames, " frames but the data section holds ",
             complete, " complete ones; reading those (strict refuses such a file)");
    L.frames = complete;
    info.truncated = true;
  }
}

}  // namespace

C3dRecording c3d_from_bytes(const uint8_t* data, size_t size, const std::string& source,
                            const C3dReadOptions& options) {
  options.validate();
  const ParameterSection ps = locate_parameters(data, size, source);
  C3dRecording out;
  C3dInfo& info = out.info;
  info.processor = C3dProcessor(ps.processor);
  info.parameter_block = ps.first_block;
  info.parameter_blocks = ps.blocks;
  const Bytes b(data, size, source, info.processor);
  const ParameterTable table = c3d::parse_parameters(b, ps.start + 4, ps.end);
  for (const Parameter& p : table.params) info.parameters.push_back(p.group + ":" + p.name);

  Layout L;
  point_format(b, table, &L, &info);
  const double rate = point_rate(b, table);
  point_units(b, table, &info);
  analog_format(b, table, source, &L, &info);
  data_start(b, table, source, ps, &L, &info);
  frames_in_file(b, table, source, size, options, &L, &info);

  MarkerRecording& rec = out.markers;
  rec.names = point_labels(b, table, L.points);
  rec.rate_hz = rate;
  rec.source = source;
  read_points(b, L, options, &out);
  return out;
}

C3dRecording read_c3d(const std::string& path, const C3dReadOptions& options) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw core::InputError(path, "cannot open the C3D file");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) throw core::InputError(path, "read error");
  return c3d_from_bytes(bytes.data(), bytes.size(), path, options);
}

}  // namespace fingertrack::io
