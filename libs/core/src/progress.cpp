#include "fingertrack/core/progress.h"

#include <unistd.h>

#include <chrono>
#include <cmath>

namespace fingertrack::core {

Progress::Progress(std::string label, int64_t total, Options options, std::FILE* out)
    : label_(std::move(label)), total_(total), options_(std::move(options)), out_(out) {
  tty_ = options_.force_tty >= 0 ? options_.force_tty == 1 : isatty(fileno(out_)) == 1;
  start_ = last_print_ = now();
}

double Progress::now() const {
  if (options_.clock) return options_.clock();
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Progress::~Progress() {
  if (!finished_) finish();
}

std::string Progress::format_duration(double seconds) {
  char buf[64];
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) {
    std::snprintf(buf, sizeof buf, "%.1fs", seconds);
  } else if (seconds < 3600) {
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(seconds / 60), int(seconds) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(seconds / 3600), (int(seconds) % 3600) / 60);
  }
  return buf;
}

void Progress::set(int64_t done) {
  done_ = done;
  if (!options_.enabled) return;
  const double t = now();
  const double since = t - last_print_;
  if ((tty_ && since >= 0.1) || (!tty_ && since >= options_.plain_interval_s)) {
    last_print_ = t;
    print(false);
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (options_.enabled) print(true);
}

void Progress::print(bool final_line) {
  const double elapsed = now() - start_;
  const double rate = elapsed > 0 ? double(done_) / elapsed : 0.0;
  std::string line = label_ + ": " + std::to_string(done_);
  if (total_ > 0) {
    char pct[32];
    std::snprintf(pct, sizeof pct, " (%.0f%%)", 100.0 * double(done_) / double(total_));
    line += "/" + std::to_string(total_) + " " + options_.unit + pct;
  } else {
    line += " " + options_.unit;
  }
  char r[64];
  std::snprintf(r, sizeof r, ", %.4g %s/s", rate, options_.unit.c_str());
  line += r;
  if (final_line) {
    line += ", took " + format_duration(elapsed);
  } else if (total_ > 0 && rate > 0) {
    line += ", ETA " + format_duration(double(total_ - done_) / rate);
  }
  if (!status_.empty()) line += ", " + status_;
  if (tty_) {
    std::fprintf(out_, "\r\033[K%s%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(out_, "%s\n", line.c_str());
  }
  std::fflush(out_);
}

}  // namespace fingertrack::core
