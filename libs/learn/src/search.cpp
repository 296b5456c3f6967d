#include "fingertrack/learn/search.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <toml++/toml.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/learn/augmentation.h"

namespace fs = std::filesystem;

namespace fingertrack {

namespace {

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return os.str();
}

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
    FT_CHECK_INPUT(known, path + ":" + std::to_string(node.source().begin.line),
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
  for (NetOptions* net : {&o.marker, &o.joint}) {
    const std::string p = net == &o.marker ? "marker." : "joint.";
    const NetOptions& b = net == &o.marker ? base.marker : base.joint;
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
      throw InputError(where, p + "width / depth / dropout_rate must be numbers");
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

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

SearchSpace load_search_space(const std::string& path) {
  toml::table t;
  try {
    t = toml::parse(read_text_file(path), path);
  } catch (const toml::parse_error& e) {
    throw InputError(path + ":" + std::to_string(e.source().begin.line),
                     "invalid TOML: " + std::string(e.description()));
  }
  SearchSpace s;
  s.path = path;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string where = path + ":" + std::to_string(node.source().begin.line);
    if (key == "mode") {
      s.mode = node.value_or(std::string());
      FT_CHECK_INPUT(s.mode == "grid" || s.mode == "random", where, "mode = \"", s.mode,
                     "\": expected \"grid\" or \"random\"");
    } else if (key == "trials") {
      FT_CHECK_INPUT(node.is_integer() && node.as_integer()->get() >= 1, where,
                     "trials must be an integer >= 1");
      s.trials = int(node.as_integer()->get());
    } else if (key == "seed") {
      FT_CHECK_INPUT(node.is_integer() && node.as_integer()->get() >= 0, where,
                     "seed must be a non-negative integer");
      s.seed = uint64_t(node.as_integer()->get());
    } else if (key == "params") {
      FT_CHECK_INPUT(node.is_table(), where, "params must be a table");
      std::vector<std::pair<std::string, const toml::node*>> params;
      collect(*node.as_table(), "", path, &params);
      for (const auto& [pkey, pnode] : params) {
        const std::string pw = path + ":" + std::to_string(pnode->source().begin.line) + " (" + pkey + ")";
        SearchParam p;
        p.key = pkey;
        if (const toml::table* r = pnode->as_table()) {
          for (const auto& [rk, rv] : *r) {
            const std::string rks(rk.str());
            FT_CHECK_INPUT(rks == "min" || rks == "max" || rks == "log" || rks == "integer", pw,
                           "unknown range key '", rks, "' (min, max, log, integer)");
          }
          p.is_range = true;
          const auto mn = (*r)["min"].value<double>(), mx = (*r)["max"].value<double>();
          FT_CHECK_INPUT(mn && mx && *mn <= *mx, pw, "a range needs numbers min <= max");
          p.min = *mn;
          p.max = *mx;
          p.log = (*r)["log"].value_or(false);
          p.integer = (*r)["integer"].value_or(false);
          FT_CHECK_INPUT(!p.log || p.min > 0, pw, "a log range needs min > 0");
        } else if (const toml::array* a = pnode->as_array()) {
          for (const toml::node& v : *a) p.values.push_back(node_text(v));
          FT_CHECK_INPUT(!p.values.empty(), pw, "the list of values is empty");
        } else {
          p.values.push_back(node_text(*pnode));
        }
        // Each value must be acceptable on its own (the whole trial is validated later).
        for (const std::string& v : p.values) {
          TrainOptions probe;
          if (!is_shorthand(pkey)) set_train_option(&probe, pkey, v, pw);
        }
        s.params.push_back(std::move(p));
      }
    } else {
      throw InputError(where, "unknown key '" + key + "' (mode, trials, seed, params)");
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
    r.dataset = dataset;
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
  prepare_output_dir(options.out, options.force);
  write_text_file_atomic(options.out + "/search_space.toml", read_text_file(space.path));
  write_text_file_atomic(options.out + "/base_config.toml", to_toml(base));
  log_info("search: ", s.trials.size(), " trials, ", options.jobs, " at a time");

  std::atomic<size_t> next{0};
  std::mutex mu;
  Progress::Options popt;
  popt.unit = "trials";
  popt.enabled = options.progress;
  Progress progress("search", int64_t(s.trials.size()), popt);
  auto worker = [&]() {
    for (;;) {
      const size_t i = next++;
      if (i >= s.trials.size()) return;
      const SearchTrial& t = s.trials[i];
      const std::string dir = options.out + "/trials/" + t.name;
      const auto t0 = std::chrono::steady_clock::now();
      TrialOutcome o;
      try {
        o = runner(t, dir);
      } catch (const std::exception& e) {
        o.ok = false;
        o.error = e.what();
      }
      o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard<std::mutex> lock(mu);
      s.outcomes[i] = o;
      progress.add(1);
      if (!o.ok) log_warn("search: ", t.name, " failed: ", o.error);
    }
  };
  std::error_code ec;
  fs::create_directories(options.out + "/trials", ec);
  FT_CHECK_INPUT(!ec, options.out, "cannot create trials/: ", ec.message());
  const int jobs = std::max(1, std::min<int>(options.jobs, int(s.trials.size())));
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& th : threads) th.join();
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
  csv << ",models,epochs,val_rmse,val_mae,unit,seconds,error\n";
  int rank = 0;
  for (int i : s.ranking) {
    const SearchTrial& t = s.trials[size_t(i)];
    const TrialOutcome& o = s.outcomes[size_t(i)];
    csv << (o.ok ? std::to_string(++rank) : "") << "," << t.name << ","
        << (o.ok ? std::to_string(o.score) : "") << "," << (o.ok ? "ok" : "failed");
    for (const auto& [k, v] : t.values) csv << "," << csv_field(v);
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
  write_text_file_atomic(options.out + "/search.csv", csv.str());

  if (!s.ranking.empty() && s.outcomes[size_t(s.ranking.front())].ok) {
    const SearchTrial& best = s.trials[size_t(s.ranking.front())];
    s.best_dir = options.out + "/trials/" + best.name;
    const std::string link = options.out + "/best";
    fs::remove(link, ec);
    fs::create_directory_symlink("trials/" + best.name, link, ec);
    if (ec) log_warn("search: cannot link ", link, " to the best trial: ", ec.message());
    if (!options.keep_all) {
      for (const SearchTrial& t : s.trials) {
        if (t.name == best.name) continue;
        for (const char* m : {"marker", "joint"})
          for (const char* f : {"best.pt", "last.pt"})
            fs::remove(options.out + "/trials/" + t.name + "/" + m + "/" + f, ec);
      }
    }
  }
  return s;
}

}  // namespace fingertrack
