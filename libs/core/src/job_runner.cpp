#include "fingertrack/core/job_runner.h"

#include <algorithm>
#include <thread>
#include <vector>

namespace fingertrack::core {

void JobContext::add_progress(int64_t n) {
  if (!progress_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  progress_->add(n);
}

void JobContext::set_status(const std::string& status) {
  if (!progress_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  progress_->set_status(status);
}

int resolve_job_threads(int threads, int64_t n) {
  int64_t t = threads > 0 ? threads : int64_t(std::max(1u, std::thread::hardware_concurrency()));
  t = std::min(t, n);
  return int(std::max<int64_t>(1, t));
}

struct JobRunState {
  explicit JobRunState(Progress* progress) : context(progress) {}
  JobContext context;
  std::atomic<int64_t> next{0};
  std::atomic<int64_t> finished{0};
  std::exception_ptr error;  // the first one, under context.mutex_

  void fail(std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(context.mutex_);
    if (!error) error = std::move(e);
    context.failed_ = true;
  }
};

void run_jobs(int64_t n, const JobOptions& options,
              const std::function<void(int64_t, JobContext&)>& job, JobStats* stats) {
  JobRunState state(options.progress);
  const int threads = resolve_job_threads(options.threads, n);
  auto worker = [&] {
    while (!state.context.cancelled()) {
      const int64_t i = state.next.fetch_add(1);
      if (i >= n) return;
      try {
        job(i, state.context);
        state.finished.fetch_add(1);
        if (options.count_jobs) state.context.add_progress(1);
      } catch (...) {
        state.fail(std::current_exception());
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(size_t(threads - 1));
  try {
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  } catch (...) {
    state.fail(std::current_exception());  // no thread for it: stop the others, then report
  }
  worker();
  for (std::thread& t : pool) t.join();
  if (stats) {
    stats->finished = state.finished.load();
    stats->threads = int(pool.size()) + 1;
    // Every index handed out was started; the rest were skipped.
    stats->skipped = n > 0 ? n - std::min(n, state.next.load()) : 0;
  }
  if (state.error) std::rethrow_exception(state.error);
}

}  // namespace fingertrack::core
