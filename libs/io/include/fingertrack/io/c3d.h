#pragma once
// C3D motion-capture files (c3d.org specification, 512-byte blocks): 3D points with their
// residual / camera word, parameters in groups, analog samples interleaved per frame.
//
// Reader: processor types Intel (84, little-endian IEEE), DEC (85, little-endian integers,
// VAX F-floats) and MIPS (86, big-endian IEEE); integer storage (POINT:SCALE > 0, values
// times the scale) and float storage (POINT:SCALE < 0, values as stored, |scale| used only
// for the residual); POINT:LABELS, LABELS2, ... ; POINT:UNITS mm / cm / m converted to
// metres (one entry, or one per point as some writers store it); analog samples skipped. A
// point whose residual word is negative is invalid: NaN and not visible. Every offset is
// checked against the buffer: a corrupt file gives InputError naming the file, the byte
// offset and what was expected. A data section holding fewer frames than the header
// announces (an export cut short) gives the complete frames it holds, with a warning, or
// InputError with `strict`.
//
// Writer: Intel, float storage (or integer, by option), millimetres by default, one label
// parameter per 255 markers (LABELS, LABELS2, ...), no analog channels.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/io/recording.h"

namespace fingertrack::io {

enum class C3dProcessor { kIntel = 84, kDec = 85, kMips = 86 };
const char* to_string(C3dProcessor p);

struct C3dReadOptions {
  // Also treat a point at exactly (0, 0, 0) as missing. Off by default: the specification
  // marks invalid points by a negative residual, but some writers only zero them.
  bool zero_is_missing = false;
  // Refuse a data section shorter than the announced frame count (default: read the
  // complete frames and warn).
  bool strict = false;
  void validate() const {}  // no constrained fields; kept for the options convention
};

// What the reader found, beyond the markers themselves.
struct C3dInfo {
  C3dProcessor processor = C3dProcessor::kIntel;
  bool float_storage = false;      // POINT:SCALE < 0
  double point_scale = 0.0;        // POINT:SCALE as stored (sign included)
  std::string units;               // POINT:UNITS as stored ("mm" when absent: c3d default);
                                   // with one entry per point, the (common) entry
  bool units_assumed = false;      // POINT:UNITS was absent
  double metres_per_unit = 0.001;
  int64_t first_frame = 1;         // header word 4 / TRIAL:ACTUAL_START_FIELD
  int64_t declared_frames = 0;     // frames the header / parameters announce
  bool truncated = false;          // the data section held fewer (the markers hold those)
  int num_points = 0;
  int analog_channels = 0;         // ANALOG:USED (or header word 3 / word 10)
  int analog_samples_per_frame = 0;  // per channel, header word 10
  double analog_rate_hz = 0.0;
  int parameter_block = 2;         // first block of the parameter section (1-based)
  int parameter_blocks = 0;        // its length in blocks
  int data_start_block = 0;        // first block of the data section (1-based)
  int64_t invalid_points = 0;      // point samples with a negative residual
  std::vector<std::string> parameters;  // "GROUP:NAME" of every parameter, file order
  std::vector<float> residual_m;   // [T, M] residual in metres; NaN where invalid
  std::vector<uint8_t> camera_mask;  // [T, M] cameras that saw the point (7 bits)
};

struct C3dRecording {
  MarkerRecording markers;
  C3dInfo info;
};

C3dRecording read_c3d(const std::string& path, const C3dReadOptions& options = {});
// Parses a whole C3D file held in memory; `source` names it in errors.
C3dRecording c3d_from_bytes(const uint8_t* data, size_t size, const std::string& source,
                            const C3dReadOptions& options = {});

enum class C3dStorage { kFloat, kInteger };

struct C3dWriteOptions {
  C3dStorage storage = C3dStorage::kFloat;  // float is exact; integer quantises to the scale
  std::string units = "mm";                 // "mm" or "m" (POINT:UNITS)
  // Throws InputError("C3dWriteOptions", ...) naming the field, value and rule.
  void validate() const;
};

// The recording must pass validate_marker_recording. Writes atomically.
void write_c3d(const std::string& path, const MarkerRecording& rec,
               const C3dWriteOptions& options = {});
std::vector<uint8_t> c3d_to_bytes(const MarkerRecording& rec, const C3dWriteOptions& options = {},
                                  const std::string& where = "c3d");

// Number codecs of the three processor types (4 bytes for floats, 2 for integers), used by
// the reader and writer and exposed so tests can check them against hand-built bytes.
// decode returns false for a DEC reserved operand (sign set, exponent zero).
bool c3d_decode_float(const uint8_t* bytes, C3dProcessor p, float* value);
void c3d_encode_float(float value, C3dProcessor p, uint8_t* bytes);
int16_t c3d_decode_int16(const uint8_t* bytes, C3dProcessor p);
void c3d_encode_int16(int16_t value, C3dProcessor p, uint8_t* bytes);

}  // namespace fingertrack::io
