#include "fingertrack/dataset/build.h"

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>

#include "build_steps.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"

namespace fingertrack::dataset {

namespace fs = std::filesystem;
using namespace detail;

void BuildOptions::validate() const {
  FT_CHECK_INPUT(!out_dir.empty(), "--out", "the output folder is missing");
  FT_CHECK_INPUT(jobs >= 0, "--jobs", "must be >= 0 (0 = all cores), not ", jobs);
  FT_CHECK_INPUT(shard_count >= 1 && shard_index >= 1 && shard_index <= shard_count, "--shard",
                 "expected K/N with 1 <= K <= N, not ", shard_index, "/", shard_count);
}

std::string BuildSummary::to_text() const {
  std::ostringstream o;
  char buf[256];
  for (const TakeReport& t : takes) {
    if (!t.mine) continue;
    if (t.built)
      std::snprintf(buf, sizeof buf, "  %-24s %-6s %-8s built   %7lld frames, %7lld valid, %.2f mm RMS, %.1f s\n", t.name.c_str(),
                    t.split.c_str(), t.subject.c_str(), (long long)t.frames, (long long)t.valid_frames, t.marker_rms_mm,
                    t.seconds);
    else
      std::snprintf(buf, sizeof buf, "  %-24s %-6s %-8s up to date\n", t.name.c_str(), t.split.c_str(), t.subject.c_str());
    o << buf;
  }
  std::snprintf(buf, sizeof buf, "dataset %s: %d takes built, %d up to date, %d calibrations (%.1f s), %.1f s\n",
                out_dir.c_str(), built, skipped, calibrations, calibration_s, wall_s);
  o << buf;
  if (finalized) o << "  manifest " << manifest_path << (card ? ", card " + (fs::path(out_dir) / "card.md").string() : "") << "\n";
  else o << "  shard done: run `fingertrack dataset merge` when every shard has finished\n";
  return o.str();
}

BuildSummary build_dataset(const Recipe& input_recipe, const BuildOptions& bo) {
  bo.validate();
  const auto t0 = std::chrono::steady_clock::now();
  check_out_dir(bo.out_dir, input_recipe.name);
  Recipe recipe = input_recipe;
  const std::vector<TakeSpec> takes = recipe.simulated ? simulated_takes(input_recipe, bo, &recipe) : recipe.takes;
  std::vector<std::unique_ptr<Work>> work = plan(recipe, takes, bo);
  BuildSummary sum;
  sum.out_dir = bo.out_dir;
  std::set<std::string> todo_subjects;
  for (auto& w : work) {
    TakeState old;
    w->todo = w->mine && !up_to_date(bo.out_dir, w->spec.name, w->key, &old);
    if (w->todo) todo_subjects.insert(w->spec.subject);
  }
  // Load what the calibrations and the fusions need: the takes to do and, with per-subject
  // calibration, the takes that calibrate a subject with something to do.
  const bool per_subject = recipe.calibration != CalibrationScope::kTake;
  std::vector<Work*> load;
  for (auto& w : work)
    if (w->todo || (per_subject && w->source && todo_subjects.count(w->spec.subject))) load.push_back(w.get());
  detail::parallel_for(int(load.size()), bo.jobs, [&](int i) { load_take(recipe, bo, load[size_t(i)]); });
  const std::vector<CalibrationGroup> groups = calibration_groups(recipe, load, todo_subjects);
  std::mutex mu;
  detail::parallel_for(int(groups.size()), bo.jobs, [&](int gi) {
    const double s = calibrate_group(recipe, groups[size_t(gi)]);
    std::lock_guard<std::mutex> lock(mu);
    sum.calibrations += 1;
    sum.calibration_s += s;
  });

  std::error_code ec;
  std::vector<Work*> todo;
  for (auto& w : work)
    if (w->todo) todo.push_back(w.get());
  if (!todo.empty()) {
    claim_out_dir(bo.out_dir, recipe.name);
    fs::create_directories(fs::path(bo.out_dir) / "sessions", ec);
    fs::create_directories(detail::state_dir(bo.out_dir), ec);
    FT_CHECK_INPUT(!ec, bo.out_dir, "cannot create the output folders: ", ec.message());
  }
  detail::parallel_for(int(todo.size()), bo.jobs, [&](int i) {
    Work& w = *todo[size_t(i)];
    const auto c0 = std::chrono::steady_clock::now();
    const std::string out = (fs::path(bo.out_dir) / w.state.session).string();
    try {
      fusion::finish_fusion(&w.session, w.input, *w.model, recipe.fusion, w.spec.name, w.calibration, &w.summary);
      fusion::write_fused_session(out, w.session, &w.summary);
    } catch (const core::InputError& e) {
      throw core::InputError(w.spec.where, "take '" + w.spec.name + "': " + e.what());
    }
    w.seconds += seconds_since(c0);
    w.state.key = w.key;
    w.state.session_hash = file_hash(out);
    w.state.frames = w.summary.frames;
    w.state.valid_frames = w.summary.valid_frames;
    w.state.seconds = w.seconds;
    detail::write_state(detail::state_path(bo.out_dir, w.spec.name), w.state);  // last: the take is done
    core::log_info("take '", w.spec.name, "': ", w.summary.frames, " frames, ", w.summary.valid_frames, " valid, ", w.seconds, " s");
  });

  std::set<std::string> names;
  for (const auto& w : work) {
    names.insert(w->spec.name);
    TakeReport r;
    r.name = w->spec.name;
    r.subject = w->spec.subject;
    r.split = w->spec.split;
    r.mine = w->mine;
    r.built = w->todo;
    if (w->todo) {
      r.frames = w->summary.frames;
      r.valid_frames = w->summary.valid_frames;
      r.seconds = w->seconds;
      r.marker_rms_mm = w->summary.marker_rms_mm;
      ++sum.built;
    } else if (w->mine) {
      ++sum.skipped;
    }
    sum.takes.push_back(r);
  }
  if (bo.shard_count == 1) {
    remove_stale(bo.out_dir, names);
    // A rebuild that changed nothing leaves manifest and card as they are.
    const bool same = sum.built == 0 && manifest_matches(recipe, takes, bo.out_dir) &&
                      (!bo.card || core::path_exists((fs::path(bo.out_dir) / "card.json").string()));
    if (same) {
      sum.manifest_path = (fs::path(bo.out_dir) / "manifest.toml").string();
      sum.finalized = true;
      sum.card = bo.card;
    } else {
      finalize(recipe, takes, bo, &sum);
    }
  }
  sum.wall_s = seconds_since(t0);
  return sum;
}

}  // namespace fingertrack::dataset
