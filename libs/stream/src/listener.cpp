#include "fingertrack/stream/listener.h"

#include <lo/lo.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <mutex>
#include <thread>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/strings.h"
#include "udp.h"

namespace fingertrack::stream {
namespace {

constexpr int kPollMs = 20;
constexpr double kBinUs = 0.1;
constexpr int kBins = 200000;  // 20 ms
// Frames can arrive in bursts (a capture system sending both hands at once, a sender that
// paused): 1 MiB of socket buffer is ~2000 frames of 9 markers.
constexpr int kReceiveBufferBytes = 1 << 20;

struct Slot {
  MarkerFrame frame;
  int64_t arrival_ns = 0;
};

// The bounded queue between the receiver and the worker: capacity slots allocated once; when
// full, the oldest waiting frame gives way to the new one (counted).
class FrameRing {
 public:
  FrameRing(int capacity, size_t max_markers) : slots_(size_t(capacity)) {
    for (Slot& s : slots_) {
      s.frame.p_W.reserve(3 * max_markers);
      s.frame.visible.reserve(max_markers);
    }
  }
  void push(const MarkerFrame& f, int64_t arrival_ns) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (count_ == slots_.size()) {
        ++overflow_[size_t(slots_[head_].frame.hand)];
        head_ = (head_ + 1) % slots_.size();
        --count_;
      }
      Slot& s = slots_[(head_ + count_) % slots_.size()];
      s.frame.hand = f.hand;
      s.frame.seq = f.seq;
      s.frame.time_s = f.time_s;
      s.frame.p_W.assign(f.p_W.begin(), f.p_W.end());  // within the reserved capacity
      s.frame.visible.assign(f.visible.begin(), f.visible.end());
      s.arrival_ns = arrival_ns;
      ++count_;
    }
    cv_.notify_one();
  }
  // Swaps the oldest frame into *out; false after `timeout` without one.
  bool pop(Slot* out, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return count_ > 0; })) return false;
    Slot& s = slots_[head_];
    std::swap(out->frame, s.frame);
    out->arrival_ns = s.arrival_ns;
    head_ = (head_ + 1) % slots_.size();
    --count_;
    return true;
  }
  int64_t overflow(int hand) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return overflow_[size_t(hand)];
  }

 private:
  std::vector<Slot> slots_;
  size_t head_ = 0, count_ = 0;
  std::array<int64_t, kNumHands> overflow_{};
  mutable std::mutex mutex_;
  std::condition_variable cv_;
};

}  // namespace

void ListenOptions::validate() const {
  const std::string w = "listen options";
  FT_CHECK_INPUT(!listen_url.empty(), w, "listen_url is empty (expected osc.udp://HOST:PORT)");
  FT_CHECK_INPUT(!send_url.empty(), w, "send_url is empty (expected osc.udp://HOST:PORT)");
  FT_CHECK_INPUT(!model.empty() || !model_right.empty(), w, "no model: give model and / or model_right");
  FT_CHECK_INPUT(queue_frames >= 1 && queue_frames <= 4096, w, "queue_frames ", queue_frames,
                 " must be in 1..4096");
  FT_CHECK_INPUT(std::isfinite(position_scale) && position_scale > 0 && position_scale <= 1000, w,
                 "position_scale ", position_scale, " must be in (0, 1000] (metres per input unit)");
  FT_CHECK_INPUT(std::isfinite(info_period_s) && info_period_s >= 0, w, "info_period_s ", info_period_s,
                 " must be >= 0");
  FT_CHECK_INPUT(std::isfinite(sequencer.duplicate_window_s) && sequencer.duplicate_window_s >= 0, w,
                 "sequencer.duplicate_window_s ", sequencer.duplicate_window_s, " must be >= 0");
  FT_CHECK_INPUT(std::isfinite(sequencer.late_window_s) && sequencer.late_window_s >= 0, w,
                 "sequencer.late_window_s ", sequencer.late_window_s, " must be >= 0");
  FT_CHECK_INPUT(sequencer.restart_after_late >= 1, w, "sequencer.restart_after_late ",
                 sequencer.restart_after_late, " must be >= 1");
  tracker.validate();
}

LatencyHistogram::LatencyHistogram() : bins_(size_t(kBins) + 1, 0) {}

void LatencyHistogram::add(double us) {
  if (!(us >= 0)) us = 0;
  const double b = us / kBinUs;
  bins_[b >= kBins ? size_t(kBins) : size_t(b)]++;
  ++count_;
  max_ = std::max(max_, us);
}

double LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  const double want = std::clamp(q, 0.0, 1.0) * double(count_);
  int64_t seen = 0;
  for (size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (double(seen) >= want && seen > 0) return b == size_t(kBins) ? max_ : (double(b) + 0.5) * kBinUs;
  }
  return max_;
}

HandCounts ListenSummary::total() const {
  HandCounts t;
  for (const HandCounts& h : hands) {
    t.frames_in += h.frames_in;
    t.tracked += h.tracked;
    t.held += h.held;
    t.no_pose += h.no_pose;
    t.late += h.late;
    t.duplicate += h.duplicate;
    t.resets += h.resets;
    t.lost += h.lost;
    t.tracker_errors += h.tracker_errors;
    t.outliers += h.outliers;
  }
  return t;
}

namespace {
int64_t marker_issues(const DecodeCounts& d) {
  return d.issues[size_t(PacketIssue::kNonFinite)] + d.issues[size_t(PacketIssue::kOutOfRange)];
}
std::string us(double v) { return core::detail::concat(std::round(v * 10) / 10); }
}  // namespace

std::string ListenSummary::line() const {
  const HandCounts t = total();
  return core::detail::concat("listen: ", decode.frames, " frames in, ", t.tracked + t.held + t.no_pose,
                        " tracked (", t.held, " held, ", t.no_pose, " no pose), dropped ", t.late, " late, ",
                        t.duplicate, " duplicate, ", overflow, " overflow, ", t.tracker_errors,
                        " rejected; ", decode.total_issues() - marker_issues(decode), " bad packets, ",
                        marker_issues(decode), " bad markers; ", t.lost, " lost, ", t.resets, " resets; ", sent,
                        " sent, ", send_errors, " send errors; latency p50 ", us(latency_p50_us), " us p99 ",
                        us(latency_p99_us), " us");
}

std::string ListenSummary::details() const {
  std::string s = core::detail::concat("received on ", listen_url, ", sent to ", send_url, ", ", decode.packets,
                                 " packets in ", us(duration_s), " s\n");
  for (int h = 0; h < kNumHands; ++h) {
    const HandCounts& c = hands[size_t(h)];
    if (c.frames_in == 0) continue;
    s += core::detail::concat(hand_name(h), " hand: ", c.frames_in, " frames taken, ", c.tracked, " tracked, ",
                        c.held, " held, ", c.no_pose, " no pose, ", c.late, " late, ", c.duplicate,
                        " duplicate, ", c.lost, " lost, ", c.resets, " resets; ", c.outliers,
                        " visible markers rejected as outliers\n");
  }
  s += "packet issues: " + decode.describe() + "\n";
  s += core::detail::concat("latency (packet in -> result out, ", latency_count, " frames): p50 ", us(latency_p50_us),
                      " us, p99 ", us(latency_p99_us), " us, max ", us(latency_max_us), " us\n");
  return s;
}

struct Listener::Impl {
  ListenOptions options;
  std::array<std::unique_ptr<runtime::Tracker>, kNumHands> trackers;
  std::array<std::unique_ptr<ResultEncoder>, kNumHands> encoders;
  std::array<FrameSequencer, kNumHands> sequencers;
  std::unique_ptr<PacketDecoder> decoder;
  std::unique_ptr<FrameRing> ring;
  UdpEndpoint bound, dest;
  int rx = -1, tx = -1;
  bool ran = false;

  ~Impl() {
    if (rx >= 0) close(rx);
    if (tx >= 0) close(tx);
  }
};

Listener::Listener(const ListenOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& s = *impl_;
  s.options = options;
  // --model takes the side its file says unless --model-right is given too (then it is the left).
  if (!options.model.empty()) {
    auto tr = std::make_unique<runtime::Tracker>(options.model, options.tracker);
    int hand = options.model_right.empty() ? parse_hand(tr->bundle().hand) : 0;
    if (hand < 0) hand = 0;
    if (!options.model_right.empty() && tr->bundle().hand != "left")
      core::log_warn("listen: ", options.model, " is a ", tr->bundle().hand, " hand model, used for the left hand");
    s.trackers[size_t(hand)] = std::move(tr);
  }
  if (!options.model_right.empty()) {
    FT_CHECK_INPUT(!s.trackers[1], options.model_right, "given for the right hand, but ", options.model,
                   " is a right hand model too");
    s.trackers[1] = std::make_unique<runtime::Tracker>(options.model_right, options.tracker);
    if (s.trackers[1]->bundle().hand != "right")
      core::log_warn("listen: ", options.model_right, " is a ", s.trackers[1]->bundle().hand,
               " hand model, used for the right hand");
  }
  std::array<std::vector<std::string>, kNumHands> names;
  size_t max_m = 0;
  for (int h = 0; h < kNumHands; ++h) {
    if (!s.trackers[size_t(h)]) continue;
    names[size_t(h)] = s.trackers[size_t(h)]->bundle().marker_names;
    max_m = std::max(max_m, names[size_t(h)].size());
    const runtime::Tracker& tr = *s.trackers[size_t(h)];
    s.encoders[size_t(h)] =
        std::make_unique<ResultEncoder>(h, tr.bundle().joint_names, tr.bone_names(), tr.bundle().marker_names);
    s.sequencers[size_t(h)] = FrameSequencer(options.sequencer);
  }
  s.decoder = std::make_unique<PacketDecoder>(names, options.position_scale);
  s.ring = std::make_unique<FrameRing>(options.queue_frames, max_m);
  const UdpEndpoint listen = resolve_osc_udp_url(options.listen_url, "--listen");
  s.dest = resolve_osc_udp_url(options.send_url, "--send");
  s.rx = open_udp_socket(&listen, listen, "--listen", kReceiveBufferBytes);
  s.tx = open_udp_socket(nullptr, s.dest, "--send");
  s.bound = bound_endpoint(s.rx);
}

Listener::~Listener() = default;

std::string Listener::listen_url() const { return osc_udp_url(impl_->bound); }

std::string Listener::describe() const {
  std::string s;
  for (int h = 0; h < kNumHands; ++h) {
    const runtime::Tracker* tr = impl_->trackers[size_t(h)].get();
    if (!tr) continue;
    const std::string& path =
        h == 1 && !impl_->options.model_right.empty() ? impl_->options.model_right : impl_->options.model;
    std::vector<std::string> ids;
    for (size_t m = 0; m < tr->bundle().marker_names.size(); ++m)
      ids.push_back(std::to_string(m) + " " + tr->bundle().marker_names[m]);
    if (!s.empty()) s += "\n";
    s += core::detail::concat(hand_name(h), " hand: ", path, ", ", tr->num_joints(), " angles, marker ids ",
                        core::join(ids));
  }
  return s;
}

ListenSummary Listener::run(const std::atomic<bool>& stop) {
  Impl& s = *impl_;
  FT_ASSERT(!s.ran, "Listener::run called twice");
  s.ran = true;
  ListenSummary sum;
  sum.listen_url = listen_url();
  sum.send_url = osc_udp_url(s.dest);
  const int64_t t0 = now_ns();

  std::atomic<bool> done{false};
  std::thread receiver([&] {
    std::vector<uint8_t> buf(kMaxDatagramBytes);
    const PacketDecoder::Sink sink = [&](const MarkerFrame& f) { s.ring->push(f, now_ns()); };
    pollfd pfd{s.rx, POLLIN, 0};
    while (!done.load(std::memory_order_relaxed)) {
      if (poll(&pfd, 1, kPollMs) <= 0) continue;
      for (;;) {
        const ssize_t n = recv(s.rx, buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC);
        if (n < 0) break;  // EAGAIN: drained (errors on a UDP socket are transient)
        const bool truncated = size_t(n) > buf.size();
        s.decoder->decode(buf.data(), truncated ? buf.size() : size_t(n), truncated, sink);
      }
    }
  });

  LatencyHistogram latency;
  std::vector<uint8_t> out(4096);
  size_t len = 0;
  bool logged_send_error = false, logged_tracker_error = false;
  auto send = [&](const uint8_t* data, size_t n) {
    const ssize_t r = sendto(s.tx, data, n, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&s.dest.addr),
                             s.dest.len);
    if (r == ssize_t(n)) {
      ++sum.sent;
      return;
    }
    ++sum.send_errors;
    if (!logged_send_error) {
      logged_send_error = true;
      core::log_warn("listen: cannot send to ", sum.send_url, ": ", std::strerror(errno),
               "; further send errors are only counted");
    }
  };
  auto send_info = [&] {
    for (int h = 0; h < kNumHands; ++h)
      if (s.encoders[size_t(h)] && s.encoders[size_t(h)]->encode_info(&out, &len)) send(out.data(), len);
  };

  Slot slot;
  send_info();
  int64_t next_info = t0 + int64_t(s.options.info_period_s * 1e9);
  while (!stop.load(std::memory_order_relaxed)) {
    if (s.options.info_period_s > 0 && now_ns() >= next_info) {
      send_info();
      next_info = now_ns() + int64_t(s.options.info_period_s * 1e9);
    }
    if (!s.ring->pop(&slot, std::chrono::milliseconds(kPollMs))) continue;
    const MarkerFrame& f = slot.frame;
    const int h = f.hand;
    HandCounts& c = sum.hands[size_t(h)];
    runtime::Tracker& tr = *s.trackers[size_t(h)];  // the decoder passes frames of tracked hands only
    ++c.frames_in;
    const Verdict v = s.sequencers[size_t(h)].classify(f.seq, f.time_s, double(slot.arrival_ns) * 1e-9);
    if (v == Verdict::kDuplicate) {
      ++c.duplicate;
      continue;
    }
    if (v == Verdict::kLate) {
      ++c.late;
      continue;
    }
    if (v == Verdict::kReset) {
      ++c.resets;
      tr.reset();
      core::log_info("listen: ", hand_name(h), " hand: the sender restarted (time ", f.time_s,
               " s), tracker reset");
    }
    const runtime::TrackerFrame* r = nullptr;
    try {
      r = &tr.update(f.time_s, f.p_W.data(), f.visible.data(), int(f.visible.size()));
    } catch (const core::InputError& e) {
      ++c.tracker_errors;
      if (!logged_tracker_error) {
        logged_tracker_error = true;
        core::log_warn("listen: frame rejected by the tracker (", e.what(), "); further ones are only counted");
      }
      continue;
    }
    c.outliers += r->num_outliers;
    if (r->status == runtime::TrackStatus::kTracked)
      ++c.tracked;
    else if (r->status == runtime::TrackStatus::kHeld)
      ++c.held;
    else
      ++c.no_pose;
    if (s.encoders[size_t(h)]->encode(*r, f.seq, &out, &len)) send(out.data(), len);
    latency.add(double(now_ns() - slot.arrival_ns) * 1e-3);
  }
  done = true;
  receiver.join();

  sum.duration_s = double(now_ns() - t0) * 1e-9;
  sum.decode = s.decoder->counts();
  // The sequencer sees the frames the ring dropped as gaps too; lost counts the network's.
  for (int h = 0; h < kNumHands; ++h) {
    sum.overflow += s.ring->overflow(h);
    sum.hands[size_t(h)].lost = std::max<int64_t>(0, s.sequencers[size_t(h)].lost() - s.ring->overflow(h));
  }
  sum.latency_count = latency.count();
  sum.latency_p50_us = latency.quantile(0.5);
  sum.latency_p99_us = latency.quantile(0.99);
  sum.latency_max_us = latency.max();
  return sum;
}

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

ListenSummary listen_until_signalled(const ListenOptions& options) {
  Listener listener(options);
  g_stop = false;
  struct sigaction sa {}, old_int{}, old_term{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  core::log_info(listener.describe());
  core::log_info("listening on ", listener.listen_url(), ", sending to ", options.send_url,
           " (Ctrl-C or SIGTERM stops)");
  ListenSummary sum = listener.run(g_stop);
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  return sum;
}

}  // namespace fingertrack::stream
