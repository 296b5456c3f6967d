// `dataset merge`: the takes that shards built gathered into one folder, then the manifest.
#include <filesystem>
#include <set>

#include "build_steps.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"

namespace fingertrack::dataset {

namespace fs = std::filesystem;
using namespace detail;

BuildSummary merge_dataset(const Recipe& input_recipe, const std::vector<std::string>& shard_dirs, const BuildOptions& bo) {
  BuildOptions o = bo;
  o.shard_index = o.shard_count = 1;
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  check_out_dir(o.out_dir, input_recipe.name);
  Recipe recipe = input_recipe;
  FT_CHECK_INPUT(!recipe.simulated, recipe.path, "a simulated recipe builds in one folder: give it no --shard and no merge");
  const std::vector<TakeSpec> takes = recipe.takes;
  std::vector<std::unique_ptr<Work>> work = plan(recipe, takes, o);
  BuildSummary sum;
  sum.out_dir = o.out_dir;
  // Find every take first: a missing one fails the merge before anything is copied.
  std::vector<std::string> from_dir(work.size());
  std::vector<TakeState> states(work.size());
  for (size_t i = 0; i < work.size(); ++i) {
    const Work& w = *work[i];
    if (up_to_date(o.out_dir, w.spec.name, w.key, &states[i])) continue;
    for (const std::string& d : shard_dirs) {
      if (core::same_path(d, o.out_dir) || !up_to_date(d, w.spec.name, w.key, &states[i])) continue;
      from_dir[i] = d;
      break;
    }
    FT_CHECK_INPUT(!from_dir[i].empty(), w.spec.where, "take '", w.spec.name, "' is not built (with the recipe's current inputs) in any of the ",
                   shard_dirs.size(), " shard folders: run its shard first");
  }
  std::error_code ec;
  claim_out_dir(o.out_dir, recipe.name);
  fs::create_directories(fs::path(o.out_dir) / "sessions", ec);
  fs::create_directories(detail::state_dir(o.out_dir), ec);
  FT_CHECK_INPUT(!ec, o.out_dir, "cannot create the output folders: ", ec.message());
  for (size_t i = 0; i < work.size(); ++i) {
    const Work& w = *work[i];
    const TakeState& st = states[i];
    TakeReport r;
    r.name = w.spec.name;
    r.subject = w.spec.subject;
    r.split = w.spec.split;
    if (from_dir[i].empty()) {
      ++sum.skipped;
      sum.takes.push_back(r);
      continue;
    }
    const fs::path from = fs::path(from_dir[i]) / st.session, to = fs::path(o.out_dir) / st.session;
    const std::vector<std::pair<std::string, std::string>> files = {
        {from.string(), to.string()}, {fusion::summary_path(from.string()), fusion::summary_path(to.string())}};
    for (const auto& [a, b] : files) {
      core::AtomicOutput out(b);
      fs::copy_file(a, out.temp_path(), fs::copy_options::overwrite_existing, ec);
      FT_CHECK_INPUT(!ec, a, "cannot copy to ", b, ": ", ec.message());
      out.commit();
    }
    FT_CHECK_INPUT(file_hash(to.string()) == st.session_hash, from.string(),
                   "does not match its build state's hash (changed after the shard built it)");
    detail::write_state(detail::state_path(o.out_dir, w.spec.name), st);
    r.built = true;
    r.frames = st.frames;
    r.valid_frames = st.valid_frames;
    r.seconds = st.seconds;
    ++sum.built;
    sum.takes.push_back(r);
  }
  std::set<std::string> names;
  for (const TakeSpec& t : takes) names.insert(t.name);
  remove_stale(o.out_dir, names);
  finalize(recipe, takes, o, &sum);
  sum.wall_s = seconds_since(t0);
  return sum;
}

}  // namespace fingertrack::dataset
