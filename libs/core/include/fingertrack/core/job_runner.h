#pragma once
// One way to run independent jobs in parallel (sessions to simulate or fuse, methods to
// evaluate, trials to search). Jobs are handed out in index order to at most `threads`
// threads, the calling thread being one of them. The first job to throw stops the rest:
// jobs not started are skipped, running ones may poll JobContext::cancelled(), and after
// every thread has returned that first exception is rethrown as it was (type and message).
// Jobs that want a failure to be a result, not an error (search trials), catch it themselves.
#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>

#include "fingertrack/core/progress.h"

namespace fingertrack::core {

struct JobOptions {
  int threads = 0;               // at most this many at a time; 0 = one per hardware thread
  Progress* progress = nullptr;  // shared: JobContext serialises the calls to it
  bool count_jobs = false;       // true: the runner adds 1 to progress per finished job
};

// What a job sees of the run; safe to use from every job thread.
class JobContext {
 public:
  // Adds to the shared progress (no-op without one).
  void add_progress(int64_t n);
  // Status text of the shared progress (e.g. the job that just finished).
  void set_status(const std::string& status);
  // True once a job has failed: a long job may stop early (its result is discarded).
  bool cancelled() const { return failed_.load(std::memory_order_relaxed); }
  // Runs f under the run's lock, for results shared between jobs.
  template <class F>
  void locked(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    f();
  }

 private:
  friend struct JobRunState;
  explicit JobContext(Progress* progress) : progress_(progress) {}
  Progress* progress_;
  std::mutex mutex_;
  std::atomic<bool> failed_{false};
};

struct JobStats {
  int64_t finished = 0;  // jobs that returned normally
  int64_t skipped = 0;   // jobs never started because an earlier one failed
  int threads = 0;       // threads used (the caller's included)
};

// Threads `threads` resolves to for n jobs: 0 = std::thread::hardware_concurrency();
// never more than n, never less than 1.
int resolve_job_threads(int threads, int64_t n);

// Runs job(i, context) for i in [0, n). Returns when every started job has returned;
// rethrows the first exception thrown by a job. `stats`, when given, is filled either way.
void run_jobs(int64_t n, const JobOptions& options,
              const std::function<void(int64_t, JobContext&)>& job, JobStats* stats = nullptr);

}  // namespace fingertrack::core
