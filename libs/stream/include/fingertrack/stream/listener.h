#pragma once
// `fingertrack track --listen`: marker frames in over UDP (OSC or the binary form,
// stream/protocol.h), one runtime Tracker per hand, results out over OSC.
//
// Two threads: the receiver reads datagrams, decodes them and puts frames into a bounded
// ring (when it is full the oldest waiting frame is dropped: the newest wins, and a slow
// tracker lags by at most queue_frames); the worker takes frames in arrival order, orders
// them per hand (stream/sequencer.h: duplicates and late frames dropped, a sender restart
// resets that hand's tracker), tracks them and sends one bundle per frame. Sending never
// blocks (a receiver that does not keep up loses datagrams in its own socket buffer). Bad
// packets are counted per kind and logged once per kind. Memory is fixed after start.
//
// Latency is measured from the moment the receiver thread has the datagram to the moment
// the result's datagram is handed to the kernel.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/runtime/tracker.h"
#include "fingertrack/stream/protocol.h"
#include "fingertrack/stream/sequencer.h"

namespace fingertrack::stream {

struct ListenOptions {
  // osc.udp://HOST:PORT to receive on (PORT 0: a free port, see Listener::listen_url()).
  std::string listen_url;
  // osc.udp://HOST:PORT results go to.
  std::string send_url;
  // Model files; at least one. `model` tracks the hand its file says (left or right), or the
  // left hand when model_right is given too; model_right tracks the right hand.
  std::string model, model_right;
  runtime::TrackerOptions tracker;
  // Frames waiting for the tracker, at most (the ring between the two threads).
  int queue_frames = 16;
  // Unit of incoming positions, in metres (0.001: the capture software sends millimetres).
  double position_scale = 1.0;
  // Names of joints, bones and markers are re-sent this often (s) for receivers that start
  // late; 0: only at start.
  double info_period_s = 1.0;
  SequencerOptions sequencer;
  // Throws InputError("listen options", ...) naming the field, its value and the rule.
  void validate() const;
};

// Fixed-bin latency histogram (0.1 us bins up to 20 ms, one bin beyond).
class LatencyHistogram {
 public:
  LatencyHistogram();
  void add(double us);
  int64_t count() const { return count_; }
  double quantile(double q) const;  // us; 0 when empty
  double max() const { return max_; }

 private:
  std::vector<uint32_t> bins_;
  int64_t count_ = 0;
  double max_ = 0.0;
};

struct HandCounts {
  int64_t frames_in = 0;     // decoded frames taken by the worker
  int64_t tracked = 0, held = 0, no_pose = 0;
  int64_t late = 0, duplicate = 0;
  int64_t resets = 0;        // sender restarts (tracker reset)
  int64_t lost = 0;          // seq numbers that never arrived (gaps, less the ring's drops)
  int64_t tracker_errors = 0;
  int64_t outliers = 0;      // visible markers the tracker's outlier test rejected (summed over frames)
};

struct ListenSummary {
  std::string listen_url, send_url;
  double duration_s = 0.0;
  DecodeCounts decode;       // packets, frames decoded, issues per kind
  int64_t overflow = 0;      // frames dropped because the ring was full
  std::array<HandCounts, kNumHands> hands;
  int64_t sent = 0, send_errors = 0;
  int64_t latency_count = 0;
  double latency_p50_us = 0.0, latency_p99_us = 0.0, latency_max_us = 0.0;

  HandCounts total() const;
  // "listen: 1500 frames in, 1420 tracked (0 held, 0 no pose), dropped 40 late, 0 duplicate,
  //  0 overflow, 3 malformed packets; 40 lost, 0 resets; latency p50 21.3 us p99 48.0 us"
  std::string line() const;
  // Per hand and per packet issue kind, a few lines.
  std::string details() const;
};

class Listener {
 public:
  // Loads the models and binds the socket (InputError naming the option on failure).
  explicit Listener(const ListenOptions& options);
  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  // The bound address (the port filled in when 0 was asked for).
  std::string listen_url() const;
  // A line per tracked hand: its model file and marker ids ("left hand: M.pt, marker ids 0 LHAND1, ...").
  std::string describe() const;
  // Runs until *stop is true (checked every 20 ms; a signal handler may set it), then returns
  // the summary. Call once.
  ListenSummary run(const std::atomic<bool>& stop);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Listener::run until SIGINT or SIGTERM (handlers installed for the call, then restored):
// what `track --listen` does. Prints "listening on URL ..." (log_info) once bound.
ListenSummary listen_until_signalled(const ListenOptions& options);

}  // namespace fingertrack::stream
