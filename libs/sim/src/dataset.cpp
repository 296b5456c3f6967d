#include "fingertrack/sim/dataset.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/job_runner.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"

namespace fingertrack::sim {

std::vector<SessionPlan> plan_dataset(const SimOptions& o) {
  std::vector<SessionPlan> plans;
  const DatasetOptions& d = o.dataset;
  const struct {
    const char* split;
    const std::vector<std::string>* subjects;
    double minutes;
  } splits[] = {{"train", &d.train_subjects, d.train_minutes},
                {"val", &d.val_subjects, d.val_minutes},
                {"test", &d.test_subjects, d.test_minutes}};
  for (const auto& sp : splits) {
    if (sp.minutes <= 0.0 || sp.subjects->empty()) continue;
    const double per_subject = sp.minutes / double(sp.subjects->size());
    const int n = std::max(d.min_sessions_per_subject,
                           int(std::ceil(per_subject / d.session_minutes - 1e-9)));
    const int64_t frames = std::max<int64_t>(1, std::llround(per_subject * 60.0 * o.fps / n));
    for (const std::string& subject : *sp.subjects) {
      for (int k = 0; k < n; ++k) {
        SessionPlan p;
        p.subject = subject;
        char name[16];
        std::snprintf(name, sizeof name, "_%02d", k + 1);
        p.session = subject + name;
        p.split = sp.split;
        p.index = int(plans.size());
        p.num_frames = frames;
        plans.push_back(p);
      }
    }
  }
  return plans;
}

void scale_dataset(SimOptions* o, double train_minutes) {
  FT_CHECK_INPUT(train_minutes > 0.0 && std::isfinite(train_minutes), "--minutes",
                 "must be > 0, not ", train_minutes);
  FT_CHECK_INPUT(o->dataset.train_minutes > 0.0, o->source, "--minutes scales the train split, and this scenario "
                 "has none (train_minutes = 0): give its test_minutes in the scenario instead");
  const double f = train_minutes / o->dataset.train_minutes;
  o->dataset.train_minutes = train_minutes;
  o->dataset.val_minutes *= f;
  o->dataset.test_minutes *= f;
}

SimSummary run_simulation(const SimOptions& options, const SimRunOptions& run) {
  const auto wall0 = std::chrono::steady_clock::now();
  const Simulator sim(options);  // loads and checks everything before touching the disk
  const std::vector<SessionPlan> plans = plan_dataset(sim.options());
  FT_CHECK_INPUT(!plans.empty(), options.source, "the dataset plans no sessions");
  core::prepare_output_dir(run.out_dir, run.force);

  int64_t total = 0;
  for (const SessionPlan& p : plans) total += p.num_frames;

  core::Progress::Options popt;
  popt.enabled = run.progress;
  core::Progress progress("simulate", total, popt);
  std::mutex write_mutex;
  std::vector<io::OcclusionStats> stats(plans.size());
  std::vector<double> loop_s(plans.size(), 0.0);
  core::JobOptions jo;
  jo.threads = run.jobs;
  core::JobStats job_stats;
  jo.progress = &progress;
  core::run_jobs(int64_t(plans.size()), jo, [&](int64_t j, core::JobContext& ctx) {
    const size_t i = size_t(j);
    SimulatedSession s = simulate_session(sim, plans[i], run.created_by,
                                          [&](int64_t n) { ctx.add_progress(n); });
    {
      // HDF5 serialises calls internally anyway; the C++ wrappers are not meant to be
      // used from several threads at once.
      std::lock_guard<std::mutex> lock(write_mutex);
      io::write_session(run.out_dir + "/" + plans[i].session + ".h5", s.session);
    }
    io::OcclusionStatsOptions so;
    so.keep_events = false;
    stats[i] = io::compute_occlusion_stats(s.session, so);
    loop_s[i] = s.frame_loop_s;
  }, &job_stats);
  progress.finish();

  io::Manifest manifest;
  manifest.name = run.manifest_name;
  for (const SessionPlan& p : plans) {
    io::ManifestEntry e;
    e.file = p.session + ".h5";
    e.subject = p.subject;
    e.split = p.split;
    manifest.sessions.push_back(e);
  }
  SimSummary sum;
  sum.out_dir = run.out_dir;
  sum.manifest_path = run.out_dir + "/manifest.toml";
  io::write_manifest(sum.manifest_path, manifest);

  sum.jobs = job_stats.threads;
  std::vector<double> durations;
  for (size_t i = 0; i < plans.size(); ++i) {
    const SessionPlan& p = plans[i];
    auto it = std::find_if(sum.splits.begin(), sum.splits.end(),
                           [&](const SplitSummary& s) { return s.split == p.split; });
    if (it == sum.splits.end()) {
      sum.splits.push_back({p.split, 0, 0, 0, 0.0});
      it = sum.splits.end() - 1;
    }
    ++it->sessions;
    if (i == 0 || plans[i - 1].subject != p.subject) ++it->subjects;
    it->frames += p.num_frames;
    it->duration_s += double(p.num_frames) / sim.options().fps;
    ++sum.sessions;
    sum.frames += p.num_frames;
    sum.duration_s += double(p.num_frames) / sim.options().fps;
    sum.frame_loop_cpu_s += loop_s[i];
    const io::OcclusionStats& st = stats[i];
    if (sum.markers.empty()) {
      sum.markers = st.markers;
      for (io::MarkerMissing& m : sum.markers) m = io::MarkerMissing{m.name, 0, 0.0, 0, 0.0};
      sum.occluded_at_once.assign(st.occluded_at_once.size(), 0);
    }
    for (size_t m = 0; m < st.markers.size(); ++m) {
      sum.markers[m].missing_frames += st.markers[m].missing_frames;
      sum.markers[m].num_events += st.markers[m].num_events;
      sum.markers[m].longest_s = std::max(sum.markers[m].longest_s, st.markers[m].longest_s);
    }
    for (size_t k = 0; k < st.occluded_at_once.size(); ++k)
      sum.occluded_at_once[k] += st.occluded_at_once[k];
    durations.insert(durations.end(), st.event_durations_s.begin(), st.event_durations_s.end());
  }
  for (io::MarkerMissing& m : sum.markers)
    m.missing_percent = sum.frames > 0 ? 100.0 * double(m.missing_frames) / double(sum.frames) : 0.0;
  sum.durations = io::summarize_durations(durations, 0.36);
  for (const auto& entry : std::filesystem::directory_iterator(run.out_dir))
    if (entry.is_regular_file()) sum.bytes_on_disk += entry.file_size();
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return sum;
}

std::string format_summary(const SimSummary& s) {
  std::ostringstream os;
  char buf[256];
  os << "simulated dataset: " << s.out_dir << " (manifest " << s.manifest_path << ")\n";
  for (const SplitSummary& sp : s.splits) {
    std::snprintf(buf, sizeof buf, "  %-5s %2d sessions, %d subjects, %8lld frames, %6.1f min\n",
                  sp.split.c_str(), sp.sessions, sp.subjects, (long long)sp.frames,
                  sp.duration_s / 60.0);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "  total %2d sessions, %lld frames, %.1f min\n", s.sessions,
                (long long)s.frames, s.duration_s / 60.0);
  os << buf << "missing per marker (% of frames, occlusions, longest):\n";
  for (const io::MarkerMissing& m : s.markers) {
    std::snprintf(buf, sizeof buf, "  %-10s %6.2f %%  %7lld  %6.2f s\n", m.name.c_str(),
                  m.missing_percent, (long long)m.num_events, m.longest_s);
    os << buf;
  }
  const io::DurationSummary& d = s.durations;
  std::snprintf(buf, sizeof buf,
                "occlusion durations: %lld occlusions, p50 %.3f s, p90 %.3f s, p99 %.3f s, "
                "%.1f %% shorter than %.2f s\n",
                (long long)d.count, d.p50_s, d.p90_s, d.p99_s, 100.0 * d.short_fraction,
                d.short_threshold_s);
  os << buf << "markers hidden at once (% of frames):";
  for (size_t k = 0; k < s.occluded_at_once.size(); ++k) {
    if (s.frames == 0) break;
    std::snprintf(buf, sizeof buf, " %zu: %.1f", k, 100.0 * double(s.occluded_at_once[k]) / double(s.frames));
    os << buf;
  }
  std::snprintf(buf, sizeof buf,
                "\nsize on disk: %.1f MB; %.1f s wall with %d jobs (%.0f frames/s), "
                "frame loop %.0f frames/s per core\n",
                double(s.bytes_on_disk) / 1e6, s.wall_s, s.jobs, s.frames_per_s_wall(),
                s.frames_per_s_per_core());
  os << buf;
  return os.str();
}

}  // namespace fingertrack::sim
