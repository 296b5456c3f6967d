#include "fingertrack/core/job_runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <stdexcept>
#include <thread>
#include <vector>

#include "fingertrack/core/error.h"

namespace fingertrack::core {
namespace {

using ::testing::HasSubstr;

TEST(JobRunner, RunsEveryJobOnceWithOneAndTwoThreads) {
  for (int threads : {1, 2}) {
    std::vector<std::atomic<int>> runs(50);
    JobOptions o;
    o.threads = threads;
    JobStats st;
    run_jobs(50, o, [&](int64_t i, JobContext&) { runs[size_t(i)]++; }, &st);
    for (const auto& r : runs) EXPECT_EQ(r.load(), 1) << threads << " threads";
    EXPECT_EQ(st.finished, 50);
    EXPECT_EQ(st.skipped, 0);
    EXPECT_EQ(st.threads, threads);
  }
}

TEST(JobRunner, OneThreadRunsInOrderOnTheCallingThread) {
  std::vector<int64_t> order;
  const auto caller = std::this_thread::get_id();
  bool same_thread = true;
  JobOptions o;
  o.threads = 1;
  run_jobs(5, o, [&](int64_t i, JobContext&) {
    order.push_back(i);
    same_thread = same_thread && std::this_thread::get_id() == caller;
  });
  EXPECT_EQ(order, (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(same_thread);
}

TEST(JobRunner, ThreadsNeverExceedJobs) {
  EXPECT_EQ(resolve_job_threads(8, 3), 3);
  EXPECT_EQ(resolve_job_threads(2, 10), 2);
  EXPECT_EQ(resolve_job_threads(4, 0), 1);
  EXPECT_GE(resolve_job_threads(0, 1000), 1);
  JobStats st;
  JobOptions o;
  o.threads = 8;
  run_jobs(3, o, [](int64_t, JobContext&) {}, &st);
  EXPECT_EQ(st.threads, 3);
  run_jobs(0, o, [](int64_t, JobContext&) { FAIL() << "no job to run"; }, &st);
  EXPECT_EQ(st.finished, 0);
}

TEST(JobRunner, ErrorIsRethrownWithTypeAndMessageAndTheRestCancelled) {
  std::vector<int64_t> ran;
  JobOptions o;
  o.threads = 1;
  JobStats st;
  try {
    run_jobs(10, o, [&](int64_t i, JobContext&) {
      ran.push_back(i);
      if (i == 3) throw InputError("s3.h5", "frame 7: bad");
    }, &st);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s3.h5"));
    EXPECT_THAT(e.what(), HasSubstr("frame 7: bad"));
  }
  EXPECT_EQ(ran, (std::vector<int64_t>{0, 1, 2, 3}));  // 4..9 never started
  EXPECT_EQ(st.finished, 3);
  EXPECT_EQ(st.skipped, 6);
}

// Two threads: job 0 waits until job 1 has failed (the run is cancelled), then fails too.
// The error reported is job 1's, the first one thrown; job 0's later one is dropped.
TEST(JobRunner, FirstErrorWinsAndRunningJobsSeeTheCancellation) {
  JobOptions o;
  o.threads = 2;
  std::atomic<bool> saw_cancel{false};
  std::atomic<int> started{0};
  JobStats st;
  try {
    run_jobs(100, o, [&](int64_t i, JobContext& c) {
      started++;
      if (i == 0) {
        while (!c.cancelled()) std::this_thread::yield();
        saw_cancel = true;
        throw std::runtime_error("second error");
      }
      if (i == 1) throw std::runtime_error("first error");
    }, &st);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "first error");
  }
  EXPECT_TRUE(saw_cancel);
  EXPECT_EQ(started.load(), 2);  // job 1 ran on the other thread; nothing after it started
  EXPECT_EQ(st.finished, 0);
  EXPECT_EQ(st.skipped, 98);
}

TEST(JobRunner, ProgressIsSharedAndCounted) {
  for (int threads : {1, 2}) {
    std::FILE* f = std::tmpfile();
    ASSERT_NE(f, nullptr);
    {
      Progress::Options po;
      po.force_tty = 0;
      Progress p("jobs", 40 * 10 + 40, po, f);
      JobOptions o;
      o.threads = threads;
      o.progress = &p;
      o.count_jobs = true;  // + 1 per job
      run_jobs(40, o, [](int64_t i, JobContext& c) {
        for (int k = 0; k < 10; ++k) c.add_progress(1);
        c.set_status("job " + std::to_string(i));
      });
      p.finish();
    }
    std::rewind(f);
    char buf[512] = {};
    const size_t n = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    EXPECT_THAT(std::string(buf, n), HasSubstr("jobs: 440/440 frames (100%)")) << threads;
  }
}

TEST(JobRunner, LockedSerialisesSharedResults) {
  std::vector<int64_t> done;
  JobOptions o;
  o.threads = 2;
  run_jobs(200, o, [&](int64_t i, JobContext& c) { c.locked([&] { done.push_back(i); }); });
  EXPECT_EQ(done.size(), 200u);
}

}  // namespace
}  // namespace fingertrack::core
