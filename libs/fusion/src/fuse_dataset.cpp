#include "fingertrack/fusion/fuse_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/job_runner.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/io/manifest.h"

namespace fingertrack::fusion {

void DatasetFuseOptions::validate() const {
  FT_CHECK_INPUT(jobs >= 0 && jobs <= 4096, "dataset fuse options", "jobs = ", jobs,
                 ": must be in [0, 4096] (0 = all cores)");
}

DatasetFusionSummary summarize_dataset(const std::string& name, std::vector<FusionSummary> sessions) {
  DatasetFusionSummary d;
  d.name = name;
  d.sessions = std::move(sessions);
  // Frame-weighted over the sessions: squared errors for the RMSE, errors for the MAE.
  double se_f = 0, se_g = 0, se_i = 0, ae_f = 0, ae_g = 0, ae_i = 0;
  int64_t nf = 0, ng = 0, ni = 0;
  for (const FusionSummary& s : d.sessions) {
    d.frames += s.frames;
    d.valid_frames += s.valid_frames;
    d.tracking_cpu_s += s.tracking_time_s;
    d.calibration_max_s = std::max(d.calibration_max_s, s.calibration.time_s);
    auto acc = [](const AngleError& e, double* se, double* ae, int64_t* cnt) {
      if (!e.available) return;
      *se += e.rmse_deg * e.rmse_deg * double(e.frames);
      *ae += e.mae_deg * double(e.frames);
      *cnt += e.frames;
    };
    acc(s.fused, &se_f, &ae_f, &nf);
    acc(s.glove_only, &se_g, &ae_g, &ng);
    acc(s.ik, &se_i, &ae_i, &ni);
  }
  auto pool = [](double se, double ae, int64_t cnt) {
    PooledAngleError p;
    p.frames = cnt;
    if (cnt > 0) {
      p.rmse_deg = std::sqrt(se / double(cnt));
      p.mae_deg = ae / double(cnt);
    }
    return p;
  };
  d.fused = pool(se_f, ae_f, nf);
  d.glove_only = pool(se_g, ae_g, ng);
  d.ik = pool(se_i, ae_i, ni);
  return d;
}

std::string DatasetFusionSummary::to_text() const {
  std::string out;
  for (const FusionSummary& s : sessions) out += s.to_text();
  char buf[256];
  std::snprintf(buf, sizeof buf, "dataset %s: %d sessions, %lld frames, %lld valid\n", name.c_str(),
                int(sessions.size()), (long long)frames, (long long)valid_frames);
  out += buf;
  if (tracking_cpu_s > 0) {
    std::snprintf(buf, sizeof buf, "  fused tracking %.0f frames/s per core; calibration at most %.1f s\n",
                  double(frames) / tracking_cpu_s, calibration_max_s);
    out += buf;
  }
  auto line = [&](const char* what, const PooledAngleError& e) {
    if (e.frames == 0) return;
    std::snprintf(buf, sizeof buf, "  %-16s RMSE %.2f deg, MAE %.2f deg vs truth\n", what, e.rmse_deg, e.mae_deg);
    out += buf;
  };
  line("fused", fused);
  line("glove only", glove_only);
  line("markers-only IK", ik);
  return out;
}

DatasetFusionSummary fuse_dataset(const std::string& dir, const FusionOptions& o,
                                  const DatasetFuseOptions& dataset_options) {
  o.validate();
  dataset_options.validate();
  const io::Manifest manifest = io::read_manifest(dir);
  FT_CHECK_INPUT(!manifest.sessions.empty(), manifest.path, "the manifest lists no sessions");
  int64_t total = 0;
  // A file listed with several time ranges (a split by time) is fused once, as a whole.
  std::vector<std::string> files;
  for (const io::ManifestEntry& e : manifest.sessions) {
    if (std::find(files.begin(), files.end(), e.path) != files.end()) continue;
    FT_CHECK_INPUT(core::path_exists(e.path), manifest.path, "session file ", e.path, " does not exist");
    const io::Session info = io::read_session_info(e.path);
    total += info.num_frames * (o.compare && info.source == io::SessionSource::kSimulated ? 2 : 1);
    files.push_back(e.path);
  }
  const int n = int(files.size());
  const int jobs = dataset_options.jobs;
  core::Progress::Options po;
  po.enabled = dataset_options.progress;
  core::Progress progress("fuse " + std::to_string(n) + " sessions", total, po);
  std::vector<FusionSummary> summaries(static_cast<size_t>(n));
  FuseFileOptions fo;
  fo.hand_config = dataset_options.hand_config;
  core::JobOptions jo;
  jo.threads = jobs;  // 0 = hardware threads; capped at n
  jo.progress = &progress;
  core::run_jobs(n, jo, [&](int64_t i, core::JobContext& ctx) {
    summaries[size_t(i)] = fuse_session_file(files[size_t(i)], o, fo,
                                             [&](int64_t k) { ctx.add_progress(k); });
  });
  progress.finish();
  return summarize_dataset(manifest.name, std::move(summaries));
}

}  // namespace fingertrack::fusion
