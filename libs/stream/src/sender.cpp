#include "fingertrack/stream/sender.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>
#include <thread>

#include "fingertrack/core/error.h"
#include "fingertrack/core/hash.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/mapping.h"
#include "fingertrack/io/marker_stream.h"
#include "udp.h"

namespace fingertrack::stream {
namespace {

// splitmix64 (core/hash.h): the same faults for a seed on every platform (std distributions are not).
struct Rng {
  uint64_t s;
  double uniform() { return core::splitmix64_uniform(s); }
};

struct Item {
  double time_s;
  int session;
  int64_t frame;
};

}  // namespace

void StreamOptions::validate() const {
  const std::string w = "stream options";
  FT_CHECK_INPUT(!to_url.empty(), w, "to_url is empty (expected osc.udp://HOST:PORT)");
  FT_CHECK_INPUT(std::isfinite(speed) && speed > 0 && speed <= 1e4, w, "speed ", speed, " must be in (0, 10000]");
  const std::pair<const char*, double> probabilities[] = {
      {"drop_p", drop_p}, {"reorder_p", reorder_p}, {"duplicate_p", duplicate_p}};
  for (const auto& [name, p] : probabilities)
    FT_CHECK_INPUT(std::isfinite(p) && p >= 0 && p <= 1, w, name, " ", p, " must be a probability in [0, 1]");
  FT_CHECK_INPUT(std::isfinite(names_period_s) && names_period_s >= 0, w, "names_period_s ", names_period_s,
                 " must be >= 0");
  for (const std::string& h : hands)
    FT_CHECK_INPUT(parse_hand(h) >= 0, w, "hand '", h, "' is not left or right");
}

std::string StreamSummary::line(const std::string& to_url, int hands) const {
  return core::detail::concat("stream: ", frames, " frames of ", hands, hands == 1 ? " hand" : " hands", " in ",
                        std::round(duration_s * 100) / 100, " s to ", to_url, ": ", sent, " sent, ", dropped,
                        " dropped, ", reordered, " reordered, ", duplicated, " duplicated, ", packets,
                        " packets, ", send_errors, " send errors");
}

namespace {

// The sessions' frames in time order (checked: one or two sessions of different hands, sizes
// that match, finite times); hands[k] is session k's hand.
std::vector<Item> schedule(const std::vector<io::Session>& sessions, const StreamOptions& options,
                           std::vector<int>* hands) {
  FT_CHECK_INPUT(!sessions.empty() && sessions.size() <= size_t(kNumHands), "stream", "give one or two sessions (",
                 sessions.size(), " given)");
  FT_CHECK_INPUT(options.hands.empty() || options.hands.size() == sessions.size(), "stream", options.hands.size(),
                 " hands given for ", sessions.size(), " sessions");
  std::vector<int>& hand = *hands;
  hand.assign(sessions.size(), 0);
  std::vector<Item> items;
  for (size_t k = 0; k < sessions.size(); ++k) {
    const io::Session& s = sessions[k];
    const std::string where = "session " + (s.session.empty() ? std::to_string(k) : s.session);
    hand[k] = parse_hand(options.hands.empty() ? s.hand : options.hands[k]);
    FT_CHECK_INPUT(hand[k] >= 0, where, "hand '", s.hand, "' is not left or right");
    FT_CHECK_INPUT(k == 0 || hand[k] != hand[0], where, "is a ", hand_name(hand[k]),
                   " hand like the first session (give --hand left,right)");
    FT_CHECK_INPUT(s.num_markers() > 0 && s.num_markers() <= kMaxMarkerIds, where, s.num_markers(),
                   " markers (1..1024 can be streamed)");
    FT_CHECK_INPUT(s.time.size() == size_t(s.num_frames) &&
                       s.markers_p_W.size() == size_t(s.num_frames) * size_t(s.num_markers()) * 3 &&
                       s.markers_visible.size() == size_t(s.num_frames) * size_t(s.num_markers()),
                   where, "array sizes do not match its frames and markers");
    for (int64_t t = 0; t < s.num_frames; ++t) {
      FT_CHECK_INPUT(std::isfinite(s.time[size_t(t)]), where, "frame ", t, ": time is not finite");
      items.push_back({s.time[size_t(t)], int(k), t});
    }
  }
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.time_s < b.time_s; });
  return items;
}

}  // namespace

StreamSummary stream_sessions(const std::vector<io::Session>& sessions, const StreamOptions& options) {
  options.validate();
  std::vector<int> hand;
  const std::vector<Item> items = schedule(sessions, options, &hand);

  const UdpEndpoint dest = resolve_osc_udp_url(options.to_url, "--to");
  const int fd = open_udp_socket(nullptr, dest, "--to");
  StreamSummary sum;
  bool logged_error = false;
  auto send_bytes = [&](const std::vector<uint8_t>& b) {
    for (int attempt = 0; attempt < 50; ++attempt) {
      const ssize_t r =
          sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&dest.addr), dest.len);
      if (r == ssize_t(b.size())) {
        ++sum.packets;
        return;
      }
      if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        pollfd p{fd, POLLOUT, 0};
        poll(&p, 1, 10);
        continue;
      }
      break;
    }
    ++sum.send_errors;
    if (!logged_error) {
      logged_error = true;
      core::log_warn("stream: cannot send to ", options.to_url, ": ", std::strerror(errno));
    }
  };

  std::vector<uint8_t> buf;
  MarkerFrame frame;
  auto send_frame = [&](const Item& it) {
    const io::Session& s = sessions[size_t(it.session)];
    const size_t M = size_t(s.num_markers());
    frame.hand = hand[size_t(it.session)];
    frame.seq = options.first_seq + uint32_t(it.frame);
    frame.time_s = it.time_s;
    frame.p_W.assign(s.markers_p_W.begin() + std::ptrdiff_t(size_t(it.frame) * M * 3),
                     s.markers_p_W.begin() + std::ptrdiff_t(size_t(it.frame + 1) * M * 3));
    frame.visible.assign(s.markers_visible.begin() + std::ptrdiff_t(size_t(it.frame) * M),
                         s.markers_visible.begin() + std::ptrdiff_t(size_t(it.frame + 1) * M));
    if (options.binary)
      encode_frame_binary(frame, &buf);
    else
      encode_frame_osc(frame, &buf);
    send_bytes(buf);
    ++sum.sent;
  };
  auto send_names = [&] {
    if (options.binary) return;
    for (size_t k = 0; k < sessions.size(); ++k) {
      encode_names_osc(hand[k], sessions[k].marker_names, &buf);
      send_bytes(buf);
    }
  };

  Rng rng{options.seed};
  std::vector<std::optional<Item>> held(sessions.size());
  const int64_t t0 = now_ns();
  send_names();
  int64_t next_names = t0 + int64_t(options.names_period_s * 1e9);
  const double first_time = items.empty() ? 0.0 : items.front().time_s;
  for (const Item& it : items) {
    ++sum.frames;
    if (!options.as_fast_as_possible) {
      const int64_t due = t0 + int64_t((it.time_s - first_time) / options.speed * 1e9);
      const int64_t wait = due - now_ns();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    }
    if (options.names_period_s > 0 && now_ns() >= next_names) {
      send_names();
      next_names = now_ns() + int64_t(options.names_period_s * 1e9);
    }
    // Three draws per frame whatever the probabilities: the faults of a seed do not shift
    // when one probability changes.
    const double u_drop = rng.uniform(), u_reorder = rng.uniform(), u_dup = rng.uniform();
    if (u_drop < options.drop_p) {
      ++sum.dropped;
      continue;
    }
    std::optional<Item>& h = held[size_t(it.session)];
    if (!h && u_reorder < options.reorder_p) {
      h = it;  // sent after the next frame of its hand
      continue;
    }
    send_frame(it);
    if (u_dup < options.duplicate_p) {
      send_frame(it);
      ++sum.duplicated;
    }
    if (h) {
      send_frame(*h);
      ++sum.reordered;
      h.reset();
    }
  }
  for (std::optional<Item>& h : held)
    if (h) send_frame(*h);  // the last frame of its hand: nothing newer went before it
  sum.duration_s = double(now_ns() - t0) * 1e-9;
  close(fd);
  return sum;
}

namespace {

// A marker recording as the session stream_sessions plays (markers, time, names; no hand).
io::Session recording_session(const std::string& path, size_t k, const StreamOptions& options) {
  FT_CHECK_INPUT(!options.binary, path, "is a marker recording: its marker order is not the model's, which the "
                 "binary form's ids assume; stream it as OSC (its names are sent) or make a session of it");
  FT_CHECK_INPUT(k < options.hands.size(), path,
                 "is a marker recording, which names no hand: give --hand left or right (one per input)");
  io::MarkerRecording rec;
  if (options.mapping.empty()) {
    rec = io::read_marker_file(path, options.file);
  } else {  // the one front end (io/marker_stream.h), to the mapping's model names
    std::vector<std::string> names;
    for (const auto& pair : io::read_mapping(options.mapping).markers.pairs) names.push_back(pair.second);
    io::MarkerStreamOptions so;
    so.file = options.file;
    so.mapping = options.mapping;
    rec = io::read_marker_stream(path, names, so);
  }
  io::Session s = io::recording_session(std::move(rec), std::filesystem::path(path).stem().string());
  s.hand = options.hands[k];
  return s;
}

}  // namespace

StreamSummary stream_session_files(const std::vector<std::string>& paths, const StreamOptions& options) {
  options.validate();
  std::vector<io::Session> sessions;
  for (size_t k = 0; k < paths.size(); ++k)
    sessions.push_back(io::is_session_path(paths[k]) ? io::read_session(paths[k]) : recording_session(paths[k], k, options));
  return stream_sessions(sessions, options);
}

}  // namespace fingertrack::stream
