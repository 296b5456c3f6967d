#pragma once
// The wire formats of live streaming (docs/streaming.md is the reference; version 1).
//
// In, from the capture software to `track --listen` (UDP datagrams, one frame or more each):
//   /ft/frame  hand seq time [id x y z | id N]...    one frame of one hand
//       hand: i (0 left, 1 right) or s ("left" / "right"); seq: i or h (a counter per hand,
//       +1 per frame, wrapping at 2^32); time: d or f (seconds, the capture clock) or t (OSC
//       timetag); then per marker an id (i) and either its position (f f f or d d d, metres
//       unless the listener is told another unit) or N (not seen). A marker not listed is
//       not seen.
//   /ft/names  hand name...                          names of ids 0..n-1 for that hand
//       Until a hand's first /ft/names, an id is the model's marker index; afterwards ids map
//       by name and names the model does not track are ignored.
//   #bundle of the above (any timetag, nested to depth 4).
//   Binary form, little-endian, for capture software without an OSC library:
//       "FTM1" u8 hand, u8 0, u16 count, u32 seq, u32 0, f64 time (24 bytes), then count x
//       { u16 id, u16 flags (bit 0: seen), f32 x, f32 y, f32 z } (16 bytes each).
// Out, from the listener to the game engine: one bundle per frame and hand H (left / right),
//   /ft/H/frame   i seq, d time, i status (0 tracked, 1 held, 2 no pose yet), i visible,
//                 i predicted, f alignment residual (m)
//   /ft/H/wrist   i seq, f x y z (m), f qw qx qy qz        wrist pose X_WH in the capture world
//   /ft/H/angles  i seq, f x J (rad)                        joint angles, /ft/H/joint_names order
//   /ft/H/bones   i seq, f (qw qx qy qz) x B                local bone rotations R_PB
//   /ft/H/markers i seq, (f x y z, i predicted) x M         filled markers, world, metres
// and, at start and every info period, one bundle per hand of /ft/H/joint_names,
// /ft/H/bone_names and /ft/H/marker_names (s each).
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fingertrack/runtime/tracker.h"

namespace fingertrack::stream {

constexpr int kNumHands = 2;  // 0 left, 1 right
const char* hand_name(int hand);  // "left" / "right"
// -1 unless the text is "left" or "right".
int parse_hand(const std::string& text);

constexpr size_t kMaxDatagramBytes = 65536;
constexpr int kMaxMarkerIds = 1024;     // ids a sender may use (0..1023)
constexpr size_t kBinaryHeaderBytes = 24;
constexpr size_t kBinaryMarkerBytes = 16;

// One frame of one hand as it came in, in the model's marker order (a hidden marker NaN and 0).
struct MarkerFrame {
  int hand = 0;
  uint32_t seq = 0;
  double time_s = 0.0;
  std::vector<float> p_W;         // 3M
  std::vector<uint8_t> visible;   // M
};

// What can be wrong with an incoming packet. Frame-level issues drop the frame; marker-level
// ones (kNonFinite, kOutOfRange) only make that marker not seen.
enum class PacketIssue {
  kNotOsc,            // neither an OSC message / bundle nor the binary form
  kBadOsc,            // broken OSC (liblo cannot decode it, bad bundle framing)
  kUnknownAddress,    // an OSC address outside /ft/frame, /ft/names
  kBadArguments,      // wrong argument types or count for the address
  kBadHand,           // hand not 0 / 1 / left / right, or a hand without a model
  kBadTime,           // time not finite or beyond 1e9 s
  kBadMarkerId,       // id outside 0..1023, or >= the model's markers before /ft/names
  kDuplicateMarker,   // the same marker twice in one frame
  kBinarySize,        // binary packet shorter or longer than its count says
  kTruncated,         // datagram larger than 64 KiB
  kNonFinite,         // a NaN / infinite coordinate: that marker not seen
  kOutOfRange,        // a coordinate beyond 10 km: that marker not seen
  kCount
};
constexpr int kNumPacketIssues = int(PacketIssue::kCount);
const char* to_string(PacketIssue issue);  // "not OSC", "bad OSC", ...

struct DecodeCounts {
  std::array<int64_t, kNumPacketIssues> issues{};
  int64_t packets = 0;   // datagrams given to decode()
  int64_t frames = 0;    // frames passed to the sink
  int64_t names = 0;     // /ft/names messages applied
  int64_t total_issues() const;
  // "3 not OSC, 1 NaN coordinate" (only the non-zero kinds), "none" when all are 0.
  std::string describe() const;
};

// Turns datagrams into MarkerFrames for the hands that have a model. Bounded: no recursion
// beyond bundle depth 4, every length checked against the datagram; never throws on input.
// Each issue kind is logged (log_warn) the first time it happens, then only counted.
class PacketDecoder {
 public:
  // marker_names[h]: the model's markers of hand h, empty when hand h is not tracked.
  // scale: input position unit in metres (1 for metres, 0.001 for millimetres).
  PacketDecoder(const std::array<std::vector<std::string>, kNumHands>& marker_names, double scale);
  using Sink = std::function<void(const MarkerFrame&)>;
  // Decodes one datagram (n <= kMaxDatagramBytes; truncated: it was larger). sink(frame) is
  // called for every valid frame; the frame is reused by the next call.
  void decode(const uint8_t* data, size_t n, bool truncated, const Sink& sink);
  const DecodeCounts& counts() const { return counts_; }
  // The marker index of the model for id `id` of hand h, -1 when the model has none.
  int model_marker(int hand, int id) const;

 private:
  void decode_element(const uint8_t* data, size_t n, int depth);
  void decode_message(const uint8_t* data, size_t n);
  struct OscArgs;  // a decoded message's arguments (liblo's types stay in the .cpp)
  void decode_names(int hand, const OscArgs& a);
  void decode_frame(int hand, const OscArgs& a);
  void decode_binary(const uint8_t* data, size_t n);
  bool begin_frame(int hand, uint32_t seq, double time_s);
  // false: frame dropped (issue counted).
  bool set_marker(int id, bool seen, double x, double y, double z);
  void issue(PacketIssue kind, const std::string& detail);

  std::array<std::vector<std::string>, kNumHands> names_;
  std::array<std::vector<int>, kNumHands> id_to_marker_;   // empty: identity
  std::array<bool, kNumHands> has_names_{};
  double scale_;
  MarkerFrame frame_;
  std::vector<uint8_t> marker_set_;  // per model marker: already given in this frame
  std::vector<uint8_t> scratch_;     // liblo may modify what it decodes
  DecodeCounts counts_;
  std::array<bool, kNumPacketIssues> logged_{};
  const Sink* sink_ = nullptr;
};

// The results of one hand as the listener sends them: one bundle per frame (the five
// messages above), and the bundle of name lists.
class ResultEncoder {
 public:
  ResultEncoder(int hand, std::vector<std::string> joint_names, std::vector<std::string> bone_names,
                std::vector<std::string> marker_names);
  // Writes the bundle to out[0, *len) (out grows when needed); false when it would not fit
  // one datagram.
  bool encode(const runtime::TrackerFrame& frame, uint32_t seq, std::vector<uint8_t>* out, size_t* len) const;
  bool encode_info(std::vector<uint8_t>* out, size_t* len) const;

 private:
  std::vector<std::string> joints_, bones_, markers_, paths_;
};

// Sender side (fingertrack stream, tests, benches): one frame as an OSC /ft/frame message or
// as the binary form, ids = marker indices (hidden markers sent as `id N` / flags 0).
// Appends to *out (cleared first).
void encode_frame_osc(const MarkerFrame& frame, std::vector<uint8_t>* out);
void encode_frame_binary(const MarkerFrame& frame, std::vector<uint8_t>* out);
// /ft/names for hand h.
void encode_names_osc(int hand, const std::vector<std::string>& names, std::vector<uint8_t>* out);

}  // namespace fingertrack::stream
