#include "fingertrack/stream/protocol.h"

#include <lo/lo.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "fingertrack/core/log.h"

namespace fingertrack::stream {
namespace {

constexpr char kBinaryMagic[4] = {'F', 'T', 'M', '1'};
constexpr char kBundleTag[8] = {'#', 'b', 'u', 'n', 'd', 'l', 'e', '\0'};
constexpr int kMaxBundleDepth = 4;
constexpr double kMaxAbsTime = 1e10;         // s; an OSC timetag (since 1900) is ~4e9
constexpr double kMaxAbsCoordinate_m = 1e4;  // as the Tracker's input check

uint32_t read_be32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
template <class T>
T read_le(const uint8_t* p) {
  static_assert(std::is_trivially_copyable_v<T>);
  uint8_t b[sizeof(T)];
  for (size_t i = 0; i < sizeof(T); ++i) b[i] = p[i];  // the build targets little-endian x86-64
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
template <class T>
void append_le(std::vector<uint8_t>* out, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out->insert(out->end(), b, b + sizeof(T));
}

// A number argument of type i, h, f or d; false for any other type.
bool number_arg(char type, const lo_arg* a, double* v) {
  switch (type) {
    case LO_INT32: *v = double(a->i); return true;
    case LO_INT64: *v = double(a->h); return true;
    case LO_FLOAT: *v = double(a->f); return true;
    case LO_DOUBLE: *v = a->d; return true;
    default: return false;
  }
}

struct MessageDeleter {
  void operator()(lo_message m) const { lo_message_free(m); }
};
using MessagePtr = std::unique_ptr<std::remove_pointer_t<lo_message>, MessageDeleter>;

void serialise(lo_message m, const char* path, std::vector<uint8_t>* out) {
  size_t len = lo_message_length(m, path);
  out->assign(len, 0);
  lo_message_serialise(m, path, out->data(), &len);
  out->resize(len);
}

}  // namespace

const char* hand_name(int hand) { return hand == 1 ? "right" : "left"; }
int parse_hand(const std::string& text) {
  if (text == "left") return 0;
  if (text == "right") return 1;
  return -1;
}

const char* to_string(PacketIssue issue) {
  switch (issue) {
    case PacketIssue::kNotOsc: return "not OSC";
    case PacketIssue::kBadOsc: return "bad OSC";
    case PacketIssue::kUnknownAddress: return "unknown address";
    case PacketIssue::kBadArguments: return "bad arguments";
    case PacketIssue::kBadHand: return "bad hand";
    case PacketIssue::kBadTime: return "bad time";
    case PacketIssue::kBadMarkerId: return "bad marker id";
    case PacketIssue::kDuplicateMarker: return "duplicate marker";
    case PacketIssue::kBinarySize: return "bad binary size";
    case PacketIssue::kTruncated: return "too large";
    case PacketIssue::kNonFinite: return "non-finite coordinate";
    case PacketIssue::kOutOfRange: return "coordinate out of range";
    case PacketIssue::kCount: break;
  }
  return "?";
}

int64_t DecodeCounts::total_issues() const {
  int64_t n = 0;
  for (int64_t c : issues) n += c;
  return n;
}

std::string DecodeCounts::describe() const {
  std::string s;
  for (int k = 0; k < kNumPacketIssues; ++k) {
    if (issues[size_t(k)] == 0) continue;
    if (!s.empty()) s += ", ";
    s += std::to_string(issues[size_t(k)]) + " " + to_string(PacketIssue(k));
  }
  return s.empty() ? "none" : s;
}

PacketDecoder::PacketDecoder(const std::array<std::vector<std::string>, kNumHands>& marker_names,
                             double scale)
    : names_(marker_names), scale_(scale) {
  size_t max_m = 0;
  for (const auto& n : names_) max_m = std::max(max_m, n.size());
  frame_.p_W.reserve(3 * max_m);
  frame_.visible.reserve(max_m);
  marker_set_.reserve(max_m);
  scratch_.resize(kMaxDatagramBytes);
}

int PacketDecoder::model_marker(int hand, int id) const {
  if (hand < 0 || hand >= kNumHands || id < 0) return -1;
  if (!has_names_[size_t(hand)]) return id < int(names_[size_t(hand)].size()) ? id : -1;
  const std::vector<int>& map = id_to_marker_[size_t(hand)];
  return id < int(map.size()) ? map[size_t(id)] : -1;
}

void PacketDecoder::issue(PacketIssue kind, const std::string& detail) {
  ++counts_.issues[size_t(kind)];
  if (logged_[size_t(kind)]) return;
  logged_[size_t(kind)] = true;
  core::log_warn("listen: ", to_string(kind), " (", detail, "); further ones are only counted");
}

void PacketDecoder::decode(const uint8_t* data, size_t n, bool truncated, const Sink& sink) {
  sink_ = &sink;
  ++counts_.packets;
  if (truncated || n > kMaxDatagramBytes) {
    issue(PacketIssue::kTruncated, "a datagram larger than 64 KiB");
    return;
  }
  if (n >= 4 && std::memcmp(data, kBinaryMagic, 4) == 0) {
    decode_binary(data, n);
    return;
  }
  if (n == 0 || (data[0] != '/' && data[0] != '#')) {
    issue(PacketIssue::kNotOsc, "a packet of " + std::to_string(n) +
                                    " bytes that is neither OSC nor the binary form");
    return;
  }
  decode_element(data, n, 0);
}

void PacketDecoder::decode_element(const uint8_t* data, size_t n, int depth) {
  if (n >= 1 && data[0] == '/') {
    decode_message(data, n);
    return;
  }
  if (n < 16 || std::memcmp(data, kBundleTag, 8) != 0) {
    issue(PacketIssue::kBadOsc, "an element that is neither a message nor a bundle");
    return;
  }
  if (depth >= kMaxBundleDepth) {
    issue(PacketIssue::kBadOsc, "bundles nested deeper than 4");
    return;
  }
  size_t at = 16;  // tag + timetag (ignored: frames carry their own time)
  while (at < n) {
    if (n - at < 4) {
      issue(PacketIssue::kBadOsc, "a bundle element size cut off");
      return;
    }
    const uint32_t size = read_be32(data + at);
    at += 4;
    if (size == 0 || size % 4 != 0 || size > n - at) {
      issue(PacketIssue::kBadOsc, "a bundle element of " + std::to_string(size) + " bytes in " +
                                      std::to_string(n - at) + " remaining");
      return;
    }
    decode_element(data + at, size, depth + 1);
    at += size;
  }
}

struct PacketDecoder::OscArgs {
  int argc;
  const char* types;
  lo_arg** argv;
};

void PacketDecoder::decode_message(const uint8_t* data, size_t n) {
  std::memcpy(scratch_.data(), data, n);
  int result = 0;
  MessagePtr msg(lo_message_deserialise(scratch_.data(), n, &result));
  if (!msg) {
    issue(PacketIssue::kBadOsc, "liblo cannot decode a message (error " + std::to_string(result) + ")");
    return;
  }
  // Deserialise validated the path as a terminated string inside the message.
  const char* path = reinterpret_cast<const char*>(data);
  const bool is_frame = std::strcmp(path, "/ft/frame") == 0;
  const bool is_names = std::strcmp(path, "/ft/names") == 0;
  if (!is_frame && !is_names) {
    std::string shown(path, strnlen(path, 64));
    issue(PacketIssue::kUnknownAddress, "address " + shown);
    return;
  }
  const int argc = lo_message_get_argc(msg.get());
  const char* types = lo_message_get_types(msg.get());
  lo_arg** argv = lo_message_get_argv(msg.get());
  if (argc < 1 || !types) {
    issue(PacketIssue::kBadArguments, std::string(path) + " without arguments");
    return;
  }
  int hand = -1;
  double hv = 0;
  if (types[0] == LO_STRING)
    hand = parse_hand(std::string(&argv[0]->s, strnlen(&argv[0]->s, 16)));
  else if (types[0] == LO_INT32 && number_arg(types[0], argv[0], &hv))
    hand = (hv == 0 || hv == 1) ? int(hv) : -1;
  else {
    issue(PacketIssue::kBadArguments, std::string(path) + ": hand must be i or s");
    return;
  }
  if (hand < 0 || names_[size_t(hand)].empty()) {
    issue(PacketIssue::kBadHand, hand < 0 ? std::string("not 0, 1, left or right")
                                          : std::string("no model for the ") + hand_name(hand) + " hand");
    return;
  }

  const OscArgs args{argc, types, argv};
  if (is_names)
    decode_names(hand, args);
  else
    decode_frame(hand, args);
}

// /ft/names hand name...: the ids of the following frames are the names' positions.
void PacketDecoder::decode_names(int hand, const OscArgs& args) {
  const int argc = args.argc;
  const char* types = args.types;
  lo_arg** argv = args.argv;
  std::vector<int> map(size_t(std::min(argc - 1, kMaxMarkerIds)), -1);
  if (argc - 1 > kMaxMarkerIds) {
    issue(PacketIssue::kBadArguments, "/ft/names with more than 1024 names");
    return;
  }
  std::vector<uint8_t> used(names_[size_t(hand)].size(), 0);
  for (int a = 1; a < argc; ++a) {
    if (types[a] != LO_STRING) {
      issue(PacketIssue::kBadArguments, "/ft/names: names must be strings");
      return;
    }
    const std::string name(&argv[a]->s);
    for (size_t m = 0; m < names_[size_t(hand)].size(); ++m) {
      if (names_[size_t(hand)][m] != name) continue;
      if (used[m]) {
        issue(PacketIssue::kBadArguments, "/ft/names names " + name + " twice");
        return;
      }
      used[m] = 1;
      map[size_t(a - 1)] = int(m);
    }
  }
  const bool changed = !has_names_[size_t(hand)] || id_to_marker_[size_t(hand)] != map;
  if (changed) {
    std::string missing;
    for (size_t m = 0; m < used.size(); ++m)
      if (!used[m]) missing += (missing.empty() ? "" : ", ") + names_[size_t(hand)][m];
    core::log_info("listen: ", hand_name(hand), " hand marker names received (", argc - 1, " ids)",
             missing.empty() ? std::string() : "; never sent, so never seen: " + missing);
  }
  id_to_marker_[size_t(hand)] = std::move(map);
  has_names_[size_t(hand)] = true;
  ++counts_.names;
}

void PacketDecoder::decode_frame(int hand, const OscArgs& args) {
  const int argc = args.argc;
  const char* types = args.types;
  lo_arg** argv = args.argv;
  // /ft/frame hand seq time [id (f f f | d d d | N)]...
  if (argc < 3) {
    issue(PacketIssue::kBadArguments, "/ft/frame needs hand, seq and time");
    return;
  }
  double seq_v = 0;
  if ((types[1] != LO_INT32 && types[1] != LO_INT64) || !number_arg(types[1], argv[1], &seq_v)) {
    issue(PacketIssue::kBadArguments, "/ft/frame: seq must be i or h");
    return;
  }
  const uint32_t seq = types[1] == LO_INT32 ? uint32_t(argv[1]->i) : uint32_t(uint64_t(argv[1]->h));
  double time_s = 0;
  if (types[2] == LO_TIMETAG) {
    time_s = double(argv[2]->t.sec) + double(argv[2]->t.frac) / 4294967296.0;
  } else if ((types[2] != LO_DOUBLE && types[2] != LO_FLOAT) || !number_arg(types[2], argv[2], &time_s)) {
    issue(PacketIssue::kBadArguments, "/ft/frame: time must be d, f or t");
    return;
  }
  if (!begin_frame(hand, seq, time_s)) return;
  int a = 3;
  while (a < argc) {
    if (types[a] != LO_INT32) {
      issue(PacketIssue::kBadArguments, "/ft/frame: argument " + std::to_string(a) + " should be a marker id (i)");
      return;
    }
    const int id = argv[a]->i;
    if (a + 1 < argc && types[a + 1] == LO_NIL) {
      if (!set_marker(id, false, 0, 0, 0)) return;
      a += 2;
      continue;
    }
    double x = 0, y = 0, z = 0;
    const bool triple = a + 3 < argc && types[a + 1] == types[a + 2] && types[a + 2] == types[a + 3] &&
                        (types[a + 1] == LO_FLOAT || types[a + 1] == LO_DOUBLE) &&
                        number_arg(types[a + 1], argv[a + 1], &x) && number_arg(types[a + 2], argv[a + 2], &y) &&
                        number_arg(types[a + 3], argv[a + 3], &z);
    if (!triple) {
      issue(PacketIssue::kBadArguments, "/ft/frame: marker id " + std::to_string(id) +
                                            " is not followed by three f (or d) or by N");
      return;
    }
    if (!set_marker(id, true, x, y, z)) return;
    a += 4;
  }
  ++counts_.frames;
  (*sink_)(frame_);
}

void PacketDecoder::decode_binary(const uint8_t* data, size_t n) {
  if (n < kBinaryHeaderBytes) {
    issue(PacketIssue::kBinarySize, "a binary packet of " + std::to_string(n) + " bytes, shorter than its header");
    return;
  }
  const int hand = data[4];
  const int count = read_le<uint16_t>(data + 6);
  const uint32_t seq = read_le<uint32_t>(data + 8);
  const double time_s = read_le<double>(data + 16);
  if (n != kBinaryHeaderBytes + kBinaryMarkerBytes * size_t(count)) {
    issue(PacketIssue::kBinarySize, "a binary packet of " + std::to_string(n) + " bytes for " +
                                        std::to_string(count) + " markers (24 + 16 per marker expected)");
    return;
  }
  if (hand > 1 || names_[size_t(hand)].empty()) {
    issue(PacketIssue::kBadHand, hand > 1 ? std::string("binary hand not 0 or 1")
                                          : std::string("no model for the ") + hand_name(hand) + " hand");
    return;
  }
  if (!begin_frame(hand, seq, time_s)) return;
  for (int k = 0; k < count; ++k) {
    const uint8_t* r = data + kBinaryHeaderBytes + kBinaryMarkerBytes * size_t(k);
    const int id = read_le<uint16_t>(r);
    const bool seen = (read_le<uint16_t>(r + 2) & 1) != 0;
    if (!set_marker(id, seen, read_le<float>(r + 4), read_le<float>(r + 8), read_le<float>(r + 12))) return;
  }
  ++counts_.frames;
  (*sink_)(frame_);
}

bool PacketDecoder::begin_frame(int hand, uint32_t seq, double time_s) {
  if (!std::isfinite(time_s) || std::abs(time_s) > kMaxAbsTime) {
    issue(PacketIssue::kBadTime, "time " + std::to_string(time_s) + " s");
    return false;
  }
  const size_t M = names_[size_t(hand)].size();
  frame_.hand = hand;
  frame_.seq = seq;
  frame_.time_s = time_s;
  frame_.p_W.assign(3 * M, std::numeric_limits<float>::quiet_NaN());
  frame_.visible.assign(M, 0);
  marker_set_.assign(M, 0);
  return true;
}

bool PacketDecoder::set_marker(int id, bool seen, double x, double y, double z) {
  const int hand = frame_.hand;
  if (id < 0 || id >= kMaxMarkerIds || (!has_names_[size_t(hand)] && id >= int(frame_.visible.size()))) {
    issue(PacketIssue::kBadMarkerId,
          "marker id " + std::to_string(id) + " for the " + hand_name(hand) + " hand, whose model has " +
              std::to_string(frame_.visible.size()) + " markers (send /ft/names to map ids by name)");
    return false;
  }
  const int m = model_marker(hand, id);
  if (m < 0) return true;  // a marker the model does not track (named, not ours)
  if (marker_set_[size_t(m)]) {
    issue(PacketIssue::kDuplicateMarker, "marker id " + std::to_string(id) + " twice in one frame");
    return false;
  }
  marker_set_[size_t(m)] = 1;
  if (!seen) return true;
  const double v[3] = {x * scale_, y * scale_, z * scale_};
  for (double c : v) {
    if (!std::isfinite(c)) {
      issue(PacketIssue::kNonFinite, "marker id " + std::to_string(id) + " has a non-finite coordinate");
      return true;
    }
    if (std::abs(c) > kMaxAbsCoordinate_m) {
      issue(PacketIssue::kOutOfRange, "marker id " + std::to_string(id) + " at " + std::to_string(c) + " m");
      return true;
    }
  }
  for (int k = 0; k < 3; ++k) frame_.p_W[3 * size_t(m) + size_t(k)] = float(v[k]);
  frame_.visible[size_t(m)] = 1;
  return true;
}

namespace {

struct BundleDeleter {
  void operator()(lo_bundle b) const { lo_bundle_free_recursive(b); }
};
using BundlePtr = std::unique_ptr<std::remove_pointer_t<lo_bundle>, BundleDeleter>;

// Serialises a bundle into *out (false when it does not fit 64 KiB).
bool serialise_bundle(lo_bundle b, std::vector<uint8_t>* out, size_t* len) {
  const size_t n = lo_bundle_length(b);
  if (n > kMaxDatagramBytes - 64) return false;
  if (out->size() < n) out->resize(n);
  *len = n;
  lo_bundle_serialise(b, out->data(), len);
  return true;
}

}  // namespace

ResultEncoder::ResultEncoder(int hand, std::vector<std::string> joint_names, std::vector<std::string> bone_names,
                             std::vector<std::string> marker_names)
    : joints_(std::move(joint_names)), bones_(std::move(bone_names)), markers_(std::move(marker_names)) {
  const std::string p = std::string("/ft/") + hand_name(hand) + "/";
  for (const char* a : {"frame", "wrist", "angles", "bones", "markers", "joint_names", "bone_names", "marker_names"})
    paths_.push_back(p + a);
}

bool ResultEncoder::encode(const runtime::TrackerFrame& f, uint32_t seq, std::vector<uint8_t>* out, size_t* len) const {
  BundlePtr b(lo_bundle_new(LO_TT_IMMEDIATE));
  const int32_t s = int32_t(seq);
  lo_message m = lo_message_new();
  lo_message_add_int32(m, s);
  lo_message_add_double(m, f.timestamp_s);
  lo_message_add_int32(m, f.status == runtime::TrackStatus::kTracked ? 0 : f.status == runtime::TrackStatus::kHeld ? 1 : 2);
  lo_message_add_int32(m, f.num_visible);
  lo_message_add_int32(m, f.num_predicted);
  lo_message_add_float(m, float(f.alignment_rms_m));
  lo_bundle_add_message(b.get(), paths_[0].c_str(), m);

  m = lo_message_new();
  lo_message_add_int32(m, s);
  const Eigen::Vector3d p = f.X_WH.translation();
  const Eigen::Quaterniond q(f.X_WH.linear());
  for (double v : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()}) lo_message_add_float(m, float(v));
  lo_bundle_add_message(b.get(), paths_[1].c_str(), m);

  if (!f.angles.empty()) {
    m = lo_message_new();
    lo_message_add_int32(m, s);
    for (float a : f.angles) lo_message_add_float(m, a);
    lo_bundle_add_message(b.get(), paths_[2].c_str(), m);
  }
  if (!f.R_PB.empty()) {
    m = lo_message_new();
    lo_message_add_int32(m, s);
    for (const Eigen::Quaterniond& r : f.R_PB)
      for (double v : {r.w(), r.x(), r.y(), r.z()}) lo_message_add_float(m, float(v));
    lo_bundle_add_message(b.get(), paths_[3].c_str(), m);
  }
  m = lo_message_new();
  lo_message_add_int32(m, s);
  for (size_t k = 0; k < f.predicted.size(); ++k) {
    for (int c = 0; c < 3; ++c) lo_message_add_float(m, f.p_W[3 * k + size_t(c)]);
    lo_message_add_int32(m, f.predicted[k]);
  }
  lo_bundle_add_message(b.get(), paths_[4].c_str(), m);
  return serialise_bundle(b.get(), out, len);
}

bool ResultEncoder::encode_info(std::vector<uint8_t>* out, size_t* len) const {
  BundlePtr b(lo_bundle_new(LO_TT_IMMEDIATE));
  const std::vector<std::string>* lists[3] = {&joints_, &bones_, &markers_};
  for (int k = 0; k < 3; ++k) {
    lo_message m = lo_message_new();
    for (const std::string& n : *lists[k]) lo_message_add_string(m, n.c_str());
    lo_bundle_add_message(b.get(), paths_[size_t(5 + k)].c_str(), m);
  }
  return serialise_bundle(b.get(), out, len);
}

void encode_frame_osc(const MarkerFrame& frame, std::vector<uint8_t>* out) {
  MessagePtr m(lo_message_new());
  lo_message_add_string(m.get(), hand_name(frame.hand));
  lo_message_add_int32(m.get(), int32_t(frame.seq));
  lo_message_add_double(m.get(), frame.time_s);
  for (size_t k = 0; k < frame.visible.size(); ++k) {
    lo_message_add_int32(m.get(), int32_t(k));
    if (frame.visible[k]) {
      for (int c = 0; c < 3; ++c) lo_message_add_float(m.get(), frame.p_W[3 * k + size_t(c)]);
    } else {
      lo_message_add_nil(m.get());
    }
  }
  serialise(m.get(), "/ft/frame", out);
}

void encode_frame_binary(const MarkerFrame& frame, std::vector<uint8_t>* out) {
  out->clear();
  out->reserve(kBinaryHeaderBytes + kBinaryMarkerBytes * frame.visible.size());
  for (char c : kBinaryMagic) out->push_back(uint8_t(c));
  out->push_back(uint8_t(frame.hand));
  out->push_back(0);
  append_le<uint16_t>(out, uint16_t(frame.visible.size()));
  append_le<uint32_t>(out, frame.seq);
  append_le<uint32_t>(out, 0);
  append_le<double>(out, frame.time_s);
  for (size_t k = 0; k < frame.visible.size(); ++k) {
    append_le<uint16_t>(out, uint16_t(k));
    append_le<uint16_t>(out, frame.visible[k] ? 1 : 0);
    for (int c = 0; c < 3; ++c) append_le<float>(out, frame.visible[k] ? frame.p_W[3 * k + size_t(c)] : 0.0f);
  }
}

void encode_names_osc(int hand, const std::vector<std::string>& names, std::vector<uint8_t>* out) {
  MessagePtr m(lo_message_new());
  lo_message_add_string(m.get(), hand_name(hand));
  for (const std::string& n : names) lo_message_add_string(m.get(), n.c_str());
  serialise(m.get(), "/ft/names", out);
}

}  // namespace fingertrack::stream
