#include "fingertrack/learn/search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/job_runner.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "fingertrack/learn/augmentation.h"
#include "fingertrack/core/toml_reader.h"

namespace fs = std::filesystem;

namespace fingertrack::learn {

namespace {

bool is_shorthand(const std::string& key) {
  for (const char* net : {"marker.", "joint."})
    for (const char* s : {"width", "depth", "dropout_rate"})
      if (key == std::string(net) + s) return true;
  return false;
}

bool is_option_key(const std::string& key) {
  for (const OptionKey& k : train_option_keys())
    if (k.key == key) return true;
  return false;
}

// Flattens [params] (quoted dotted keys or nested tables) into key -> node.
void collect(const toml::table& t, const std::string& prefix, const std::string& path,
             std::vector<std::pair<std::string, const toml::node*>>* out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix + std::string(k.str());
    const bool known = is_option_key(key) || is_shorthand(key);
    if (!known && node.is_table() && !node.as_table()->contains("min")) {
      collect(*node.as_table(), key + ".", path, out);
      continue;
    }
    FT_CHECK_INPUT(known, core::toml_where(path, &node),
                   "unknown search parameter '", key,
                   "' (a training option key, or <net>.width / depth / dropout_rate)");
    out->push_back({key, &node});
  }
}

std::vector<double> dropout_pattern(double rate, size_t depth) {
  std::vector<double> d(depth, rate);
  if (!d.empty()) d.back() = 0.0;
  return d;
}

TrainOptions apply_values(const TrainOptions& base,
                          const std::vector<std::pair<std::string, std::string>>& values,
                          const std::string& where) {
  TrainOptions o = base;
  for (const auto& [key, value] : values)
    if (!is_shorthand(key)) set_train_option(&o, key, value, where);
  for (NetOptions* net : {static_cast<NetOptions*>(&o.marker), static_cast<NetOptions*>(&o.joint)}) {
    const bool marker = net == &o.marker;
    const std::string p = marker ? "marker." : "joint.";
    const NetOptions& b = marker ? static_cast<const NetOptions&>(base.marker) : base.joint;
    std::string width, depth, rate;
    for (const auto& [key, value] : values) {
      if (key == p + "width") width = value;
      if (key == p + "depth") depth = value;
      if (key == p + "dropout_rate") rate = value;
    }
    try {
      if (!width.empty() || !depth.empty()) {
        const int w = width.empty() ? net->hidden.front() : std::stoi(width);
        const int d = depth.empty() ? int(net->hidden.size()) : std::stoi(depth);
        FT_CHECK_INPUT(w >= 1 && d >= 1, where, p, "width / depth must be >= 1");
        net->hidden.assign(size_t(d), w);
      }
      if (!rate.empty()) {
        net->dropout = dropout_pattern(std::stod(rate), net->hidden.size());
      } else if (net->dropout.size() != net->hidden.size()) {
        const double r = b.dropout.empty() ? 0.0 : *std::max_element(b.dropout.begin(), b.dropout.end());
        net->dropout = dropout_pattern(r, net->hidden.size());
      }
    } catch (const std::logic_error&) {  // stoi / stod
      throw core::InputError(where, p + "width / depth / dropout_rate must be numbers");
    }
  }
  o.validate(where);
  return o;
}

std::string trial_name(int id) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "trial_%03d", id);
  return buf;
}

std::string fold_run_dir(const std::string& trial_dir, int k) {
  return trial_dir + "/fold_" + std::to_string(k);
}

// Runs the K folds of one trial in turn; the trial fails with the first failing fold.
TrialOutcome run_folds(const SearchTrial& trial, const std::string& dir, const FoldPartition& p,
                       const TrialRunner& runner) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  FT_CHECK_INPUT(!ec, dir, "cannot create the trial directory: ", ec.message());
  TrialOutcome out;
  out.ok = true;
  for (int k = 0; k < p.folds(); ++k) {
    SearchTrial f = trial;
    f.name = trial.name + "_fold" + std::to_string(k);
    f.dataset = dir + "/fold_" + std::to_string(k) + ".manifest.toml";
    write_fold_manifest(p, k, f.name, f.dataset);
    const TrialOutcome o = runner(f, fold_run_dir(dir, k));
    if (!o.ok) {
      out.ok = false;
      out.error = "fold " + std::to_string(k) + ": " + o.error;
      return out;
    }
    if (k == 0) out.result = o.result;
    out.fold_scores.push_back(o.score);
  }
  const double n = double(out.fold_scores.size());
  for (double v : out.fold_scores) out.score += v / n;
  double ss = 0.0;
  for (double v : out.fold_scores) ss += (v - out.score) * (v - out.score);
  out.score_std = std::sqrt(ss / (n - 1.0));  // K >= 2
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

SearchSpace load_search_space(const std::string& path) {
  const toml::table t = core::parse_toml_file(path);
  core::TomlReader r(t, path, "");
  r.expect_keys({"mode", "trials", "seed", "folds", "params"});
  SearchSpace s;
  s.path = path;
  s.mode = r.get_string("mode", s.mode);
  if (s.mode != "grid" && s.mode != "random")
    r.fail("mode", "= \"" + s.mode + "\": expected \"grid\" or \"random\"");
  if (r.has("trials")) {
    s.trials = r.get_int32("trials", s.trials);
    if (s.trials < 1) r.fail("trials", "= " + std::to_string(s.trials) + ": must be an integer >= 1");
  }
  if (r.has("seed")) {
    const int64_t seed = r.get_int("seed", 0);
    if (seed < 0) r.fail("seed", "must be a non-negative integer, got " + std::to_string(seed));
    s.seed = uint64_t(seed);
  }
  s.folds = r.get_int32("folds", s.folds);
  if (s.folds != 0 && s.folds < 2)
    r.fail("folds", "= " + std::to_string(s.folds) +
                        ": must be 0 (use the manifest's val split) or an integer >= 2");
  if (const toml::table* params_table = r.table("params")) {
    std::vector<std::pair<std::string, const toml::node*>> params;
    collect(*params_table, "", path, &params);
    for (const auto& [pkey, pnode] : params) {
      const std::string pw = core::toml_where(path, pnode);
      SearchParam p;
      p.key = pkey;
      if (const toml::table* range = pnode->as_table()) {
        core::TomlReader rr(*range, path, pkey);
        rr.expect_keys({"min", "max", "log", "integer"});
        rr.require("min");
        rr.require("max");
        p.is_range = true;
        p.min = rr.get_double("min", 0.0);
        p.max = rr.get_double("max", 0.0);
        if (p.min > p.max) rr.fail_rule("'" + pkey + "': a range needs min <= max");
        p.log = rr.get_bool("log", false);
        p.integer = rr.get_bool("integer", false);
        if (p.log && p.min <= 0) rr.fail("min", "must be > 0 in a log range");
      } else if (const toml::array* a = pnode->as_array()) {
        for (const toml::node& v : *a) p.values.push_back(core::toml_text_of(v));
        FT_CHECK_INPUT(!p.values.empty(), pw, "'", pkey, "': the list of values is empty");
      } else {
        p.values.push_back(core::toml_text_of(*pnode));
      }
      // Each value must be acceptable on its own (the whole trial is validated later).
      for (const std::string& v : p.values) {
        TrainOptions probe;
        if (!is_shorthand(pkey)) set_train_option(&probe, pkey, v, pw);
      }
      s.params.push_back(std::move(p));
    }
  }
  FT_CHECK_INPUT(!s.params.empty(), path, "no [params] to search over");
  if (s.mode == "grid") {
    for (const SearchParam& p : s.params)
      FT_CHECK_INPUT(!p.is_range, path, "'", p.key, "' is a range: ranges need mode = \"random\"");
  } else {
    FT_CHECK_INPUT(s.trials >= 1, path, "mode = \"random\" needs trials = N");
  }
  return s;
}

std::vector<SearchTrial> expand_search(const SearchSpace& space, const TrainOptions& base) {
  std::vector<std::vector<std::pair<std::string, std::string>>> combos;
  if (space.mode == "grid") {
    combos.push_back({});
    for (const SearchParam& p : space.params) {
      std::vector<std::vector<std::pair<std::string, std::string>>> next;
      for (const auto& c : combos)
        for (const std::string& v : p.values) {
          auto e = c;
          e.push_back({p.key, v});
          next.push_back(std::move(e));
        }
      combos = std::move(next);
      FT_CHECK_INPUT(combos.size() <= 10000, space.path, "the grid has more than 10000 trials");
    }
  } else {
    Rng rng(space.seed);
    for (int i = 0; i < space.trials; ++i) {
      std::vector<std::pair<std::string, std::string>> c;
      for (const SearchParam& p : space.params) {
        if (!p.is_range) {
          c.push_back({p.key, p.values[size_t(uniform_index(rng, p.values.size()))]});
          continue;
        }
        const double u = uniform01(rng);
        double v = p.log ? std::exp(std::log(p.min) + u * (std::log(p.max) - std::log(p.min)))
                         : p.min + u * (p.max - p.min);
        std::ostringstream os;
        if (p.integer) {
          os << std::llround(v);
        } else {
          os.precision(6);
          os << std::scientific << v;
        }
        c.push_back({p.key, os.str()});
      }
      combos.push_back(std::move(c));
    }
  }
  std::vector<SearchTrial> trials;
  for (size_t i = 0; i < combos.size(); ++i) {
    SearchTrial t;
    t.id = int(i) + 1;
    t.name = trial_name(t.id);
    t.values = combos[i];
    t.options = apply_values(base, t.values, space.path + " (" + t.name + ")");
    trials.push_back(std::move(t));
  }
  return trials;
}

FoldPartition partition_folds(std::vector<FoldPartition::Session> sessions, int folds, uint64_t seed) {
  FT_CHECK_INPUT(folds >= 2, "search", "folds = ", folds, ": k-fold needs folds >= 2");
  FT_CHECK_INPUT(int64_t(sessions.size()) >= folds, "search", "folds = ", folds, " needs at least ",
                 folds, " train / val sessions; the manifest has ", sessions.size());
  FoldPartition p;
  p.sessions = std::move(sessions);
  std::vector<std::string> subjects;
  for (const auto& s : p.sessions)
    if (std::find(subjects.begin(), subjects.end(), s.subject) == subjects.end()) subjects.push_back(s.subject);
  p.by_subject = int64_t(subjects.size()) >= folds;
  // Units: subjects or single sessions, each with its sessions and frames.
  struct Unit {
    std::vector<size_t> members;
    int64_t frames = 0;
  };
  std::vector<Unit> units;
  if (p.by_subject) {
    std::sort(subjects.begin(), subjects.end());  // the order must not depend on the manifest's
    for (const std::string& subj : subjects) {
      Unit u;
      for (size_t i = 0; i < p.sessions.size(); ++i)
        if (p.sessions[i].subject == subj) u.members.push_back(i), u.frames += p.sessions[i].frames;
      units.push_back(u);
    }
  } else {
    std::vector<size_t> order(p.sessions.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return p.sessions[a].path < p.sessions[b].path; });
    for (size_t i : order) units.push_back({{i}, p.sessions[i].frames});
  }
  // Seeded Fisher-Yates, then a stable sort by frames: the seed only breaks ties.
  Rng rng(seed);
  for (size_t i = units.size(); i > 1; --i) std::swap(units[i - 1], units[size_t(uniform_index(rng, i))]);
  std::stable_sort(units.begin(), units.end(), [](const Unit& a, const Unit& b) { return a.frames > b.frames; });
  p.fold_of.assign(p.sessions.size(), -1);
  p.fold_frames.assign(size_t(folds), 0);
  std::vector<int> fold_units(size_t(folds), 0);
  for (const Unit& u : units) {
    int best = 0;
    for (int k = 1; k < folds; ++k) {
      const auto key = [&](int f) { return std::make_pair(p.fold_frames[size_t(f)], fold_units[size_t(f)]); };
      if (key(k) < key(best)) best = k;
    }
    for (size_t i : u.members) p.fold_of[i] = best;
    p.fold_frames[size_t(best)] += u.frames;
    ++fold_units[size_t(best)];
  }
  return p;
}

FoldPartition partition_folds(const std::string& manifest, int folds, uint64_t seed) {
  const io::Manifest m = io::read_manifest(manifest);
  std::vector<FoldPartition::Session> sessions;
  for (const io::ManifestEntry& e : m.sessions) {
    if (e.split == "test") continue;  // never part of model selection
    FT_CHECK_INPUT(core::path_exists(e.path), m.path, "session file '", e.file, "' (", e.path, ") does not exist");
    // Folds are made of whole sessions: pieces of one take would land in two folds.
    FT_CHECK_INPUT(!e.has_range(), m.path, "session '", e.label(), "' has a time range (start_s / end_s); "
                   "cross-validation folds need whole sessions: give the dataset's own manifest");
    FoldPartition::Session s;
    s.path = fs::absolute(e.path).lexically_normal().string();
    s.subject = e.subject;
    s.frames = io::read_session_info(e.path).num_frames;
    sessions.push_back(std::move(s));
  }
  return partition_folds(std::move(sessions), folds, seed);
}

void write_fold_manifest(const FoldPartition& p, int k, const std::string& name, const std::string& path) {
  FT_ASSERT(k >= 0 && k < p.folds(), "write_fold_manifest: fold ", k, " of ", p.folds());
  io::Manifest m;
  m.name = name;
  // Session-level folds may put one subject's sessions in both train and val; there is no
  // test split here, so the manifest's train / test rule has nothing to check.
  m.allow_subject_overlap = !p.by_subject;
  for (size_t i = 0; i < p.sessions.size(); ++i) {
    io::ManifestEntry e;
    e.file = e.path = p.sessions[i].path;
    e.subject = p.sessions[i].subject;
    e.split = p.fold_of[i] == k ? "val" : "train";
    m.sessions.push_back(std::move(e));
  }
  io::write_manifest(path, m);
}

TrialOutcome outcome_from_run(const std::string& run_dir) {
  TrialOutcome o;
  o.result = read_run_summary(run_dir);
  o.seconds = o.result.seconds;
  o.ok = !o.result.models.empty();
  for (const RunResult::Model& m : o.result.models) {
    o.score += m.best_val_loss;
    o.ok = o.ok && m.best_epoch > 0 && std::isfinite(m.best_val_loss);
  }
  if (!o.ok) o.error = "no finished model in " + run_dir;
  return o;
}

TrialRunner in_process_trial_runner(const std::string& dataset, const std::string& models) {
  return [dataset, models](const SearchTrial& trial, const std::string& run_dir) {
    TrainRequest r;
    r.dataset = trial.dataset.empty() ? dataset : trial.dataset;
    r.models = models;
    r.out = run_dir;
    r.options = trial.options;
    run_training(r);
    return outcome_from_run(run_dir);
  };
}

std::string SearchSummary::table() const {
  std::ostringstream os;
  char buf[256];
  os << "rank  trial      score        ";
  if (!trials.empty())
    for (const auto& [k, v] : trials.front().values) os << k << "  ";
  os << "figures\n";
  int rank = 0;
  for (int i : ranking) {
    const SearchTrial& t = trials[size_t(i)];
    const TrialOutcome& o = outcomes[size_t(i)];
    std::snprintf(buf, sizeof buf, "%-5s %-10s %-12s ", o.ok ? std::to_string(++rank).c_str() : "-",
                  t.name.c_str(), o.ok ? std::to_string(o.score).c_str() : "failed");
    os << buf;
    if (o.ok && !o.fold_scores.empty()) {
      std::snprintf(buf, sizeof buf, "(+- %.6f over %zu folds)  ", o.score_std, o.fold_scores.size());
      os << buf;
    }
    for (const auto& [k, v] : t.values) os << v << "  ";
    if (o.ok) {
      for (const RunResult::Model& m : o.result.models) {
        std::snprintf(buf, sizeof buf, "%s RMSE %.3f %s (%d ep)  ", to_string(m.kind),
                      m.figures.rmse, m.figures.unit.c_str(), m.epochs);
        os << buf;
      }
    } else {
      os << o.error;
    }
    os << "\n";
  }
  return os.str();
}

SearchSummary run_search(const SearchSpace& space, const TrainOptions& base,
                         const SearchOptions& options, const TrialRunner& runner) {
  SearchSummary s;
  s.out = options.out;
  s.trials = expand_search(space, base);
  s.outcomes.resize(s.trials.size());
  core::prepare_output_dir(options.out, options.force);
  core::write_text_file_atomic(options.out + "/search_space.toml", core::read_text_file(space.path));
  core::write_text_file_atomic(options.out + "/base_config.toml", to_toml(base));
  core::log_info("search: ", s.trials.size(), " trials, ", options.jobs, " at a time");
  const bool kfold = space.folds >= 2;
  FoldPartition folds;
  if (kfold) {
    FT_CHECK_INPUT(!options.dataset.empty(), space.path, "folds = ", space.folds,
                   " needs the dataset manifest (SearchOptions::dataset)");
    folds = partition_folds(options.dataset, space.folds, space.seed);
    std::ostringstream fc;
    fc << "fold,subject,frames,session\n";
    for (size_t i = 0; i < folds.sessions.size(); ++i)
      fc << folds.fold_of[i] << "," << csv_field(folds.sessions[i].subject) << "," << folds.sessions[i].frames
         << "," << csv_field(folds.sessions[i].path) << "\n";
    core::write_text_file_atomic(options.out + "/folds.csv", fc.str());
    core::log_info("search: ", folds.folds(), "-fold cross-validation over ", folds.sessions.size(), " sessions, by ",
             folds.by_subject ? "subject" : "session", " (OUT/folds.csv)");
  }

  core::Progress::Options popt;
  popt.unit = "trials";
  popt.enabled = options.progress;
  core::Progress progress("search", int64_t(s.trials.size()), popt);
  std::error_code ec;
  fs::create_directories(options.out + "/trials", ec);
  FT_CHECK_INPUT(!ec, options.out, "cannot create trials/: ", ec.message());
  // A failed trial is a result (ranked last, its error in the table), not an error of the
  // search: the job catches it, and the other trials go on.
  core::JobOptions jo;
  jo.threads = std::max(1, options.jobs);
  jo.progress = &progress;
  jo.count_jobs = true;
  core::run_jobs(int64_t(s.trials.size()), jo, [&](int64_t j, core::JobContext&) {
    const size_t i = size_t(j);
    const SearchTrial& t = s.trials[i];
    const std::string dir = options.out + "/trials/" + t.name;
    const auto t0 = std::chrono::steady_clock::now();
    TrialOutcome o;
    try {
      o = kfold ? run_folds(t, dir, folds, runner) : runner(t, dir);
    } catch (const std::exception& e) {
      o.ok = false;
      o.error = e.what();
    }
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o.ok) core::log_warn("search: ", t.name, " failed: ", o.error);
    s.outcomes[i] = std::move(o);  // one slot per job: no lock needed
  });
  progress.finish();

  for (size_t i = 0; i < s.trials.size(); ++i) s.ranking.push_back(int(i));
  std::stable_sort(s.ranking.begin(), s.ranking.end(), [&](int a, int b) {
    const TrialOutcome &x = s.outcomes[size_t(a)], &y = s.outcomes[size_t(b)];
    if (x.ok != y.ok) return x.ok;
    return x.ok && x.score < y.score;
  });

  std::ostringstream csv;
  csv << "rank,trial,score,status";
  for (const SearchParam& p : space.params) csv << "," << csv_field(p.key);
  if (kfold) csv << ",score_std,fold_scores";
  csv << ",models,epochs,val_rmse,val_mae,unit,seconds,error\n";
  int rank = 0;
  for (int i : s.ranking) {
    const SearchTrial& t = s.trials[size_t(i)];
    const TrialOutcome& o = s.outcomes[size_t(i)];
    csv << (o.ok ? std::to_string(++rank) : "") << "," << t.name << ","
        << (o.ok ? std::to_string(o.score) : "") << "," << (o.ok ? "ok" : "failed");
    for (const auto& [k, v] : t.values) csv << "," << csv_field(v);
    if (kfold) {
      std::string fs_text;
      for (double v : o.fold_scores) fs_text += (fs_text.empty() ? "" : ";") + std::to_string(v);
      csv << "," << (o.ok ? std::to_string(o.score_std) : "") << "," << fs_text;
    }
    std::string kinds, epochs, rmse, mae, unit;
    for (const RunResult::Model& m : o.result.models) {
      const std::string sep = kinds.empty() ? "" : ";";
      kinds += sep + to_string(m.kind);
      epochs += sep + std::to_string(m.epochs);
      rmse += sep + std::to_string(m.figures.rmse);
      mae += sep + std::to_string(m.figures.mae);
      unit += sep + m.figures.unit;
    }
    csv << "," << kinds << "," << epochs << "," << rmse << "," << mae << "," << unit << ","
        << o.seconds << "," << csv_field(o.error) << "\n";
  }
  core::write_text_file_atomic(options.out + "/search.csv", csv.str());

  if (!s.ranking.empty() && s.outcomes[size_t(s.ranking.front())].ok) {
    const SearchTrial& best = s.trials[size_t(s.ranking.front())];
    // k-fold: the best trial's fold_0 run stands for it (see the header).
    const std::string best_rel = "trials/" + best.name + (kfold ? "/fold_0" : "");
    s.best_dir = options.out + "/" + best_rel;
    const std::string link = options.out + "/best";
    fs::remove(link, ec);
    fs::create_directory_symlink(best_rel, link, ec);
    if (ec) core::log_warn("search: cannot link ", link, " to the best trial: ", ec.message());
    if (!options.keep_all) {
      for (const SearchTrial& t : s.trials) {
        const std::string dir = options.out + "/trials/" + t.name;
        std::vector<std::string> runs;
        if (!kfold) runs.push_back(dir);
        for (int k = 0; kfold && k < folds.folds(); ++k) runs.push_back(fold_run_dir(dir, k));
        for (const std::string& run : runs) {
          if (options.out + "/" + best_rel == run) continue;
          for (const char* m : {"marker", "joint"})
            for (const char* f : {"best.pt", "last.pt"}) fs::remove(run + "/" + m + "/" + f, ec);
        }
      }
    }
  }
  return s;
}

}  // namespace fingertrack::learn
