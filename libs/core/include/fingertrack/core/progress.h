#pragma once
// Progress of a long command. On a terminal: one live line with count, rate and ETA,
// redrawn at most 10 times a second. Otherwise (logs, CI): a plain line every
// `plain_interval_s` seconds and at the end.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>

namespace fingertrack::core {

class Progress {
 public:
  struct Options {
    std::string unit = "frames";
    double plain_interval_s = 10.0;
    bool enabled = true;   // false: print nothing at all
    int force_tty = -1;    // -1: detect; 0/1: force plain/live (tests)
    // Seconds on a monotonic clock; empty = std::chrono::steady_clock (tests inject one).
    std::function<double()> clock;
  };
  Progress(std::string label, int64_t total, Options options, std::FILE* out = stderr);
  Progress(std::string label, int64_t total) : Progress(std::move(label), total, Options{}) {}
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void add(int64_t n = 1) { set(done_ + n); }
  void set(int64_t done);
  // Extra text shown after the counters (e.g. "loss 0.0123").
  void set_status(const std::string& status) { status_ = status; }
  void finish();

  // "1m23s", "4.2s": used for ETA and durations in messages.
  static std::string format_duration(double seconds);

 private:
  void print(bool final_line);
  double now() const;
  std::string label_;
  int64_t total_;
  Options options_;
  std::FILE* out_;
  bool tty_;
  bool finished_ = false;
  int64_t done_ = 0;
  std::string status_;
  double start_ = 0.0, last_print_ = 0.0;  // now() seconds
};

}  // namespace fingertrack::core
