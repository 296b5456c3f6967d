#include "fingertrack/dataset/build.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/dataset/card.h"
#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/fuse.h"
#include "fingertrack/fusion/import.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/mapping.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/sim/dataset.h"
#include "internal.h"

namespace fingertrack::dataset {

namespace fs = std::filesystem;
using detail::TakeState;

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

namespace {

constexpr const char* kKeyVersion = "dataset-build-1";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Which recipe a folder was built from (its stale-take cleanup must not touch another's).
fs::path owner_file(const std::string& dir) { return fs::path(dir) / ".build" / "recipe-name"; }

void claim_out_dir(const std::string& dir, const std::string& name) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / ".build", ec);
  FT_CHECK_INPUT(!ec, dir, "cannot create the output folder: ", ec.message());
  if (!path_exists(owner_file(dir).string())) write_text_file_atomic(owner_file(dir).string(), name);
}

// The output folder: new, empty, or a previous build of the same recipe (it holds .build).
void check_out_dir(const std::string& dir, const std::string& name) {
  std::error_code ec;
  // A new folder is created with its parents when the first take is written (claim_out_dir).
  if (!fs::exists(dir, ec)) {
    for (fs::path p = fs::absolute(dir).parent_path(); !p.empty(); p = p.parent_path()) {
      if (fs::exists(p, ec)) {
        FT_CHECK_INPUT(fs::is_directory(p, ec), dir, "cannot be created: ", p.string(), " is not a folder");
        break;
      }
      if (p == p.parent_path()) break;
    }
    return;
  }
  FT_CHECK_INPUT(fs::is_directory(dir, ec), dir, "is not a folder");
  if (fs::exists(fs::path(dir) / ".build", ec)) {
    const std::string owner = path_exists(owner_file(dir).string()) ? read_text_file(owner_file(dir).string()) : name;
    FT_CHECK_INPUT(owner == name, dir, "holds dataset '", owner, "', built from another recipe than '", name,
                   "' (give each dataset its own folder)");
    return;
  }
  FT_CHECK_INPUT(fs::is_empty(dir, ec), dir, "holds files that no dataset build wrote (give an empty or new folder)");
}

struct Work {
  TakeSpec spec;
  std::string key, input_key;
  bool mine = false, todo = false;
  bool source = false;  // its frames calibrate its subject (always with "subject")
  // Filled when loaded.
  std::unique_ptr<HandModel> model;
  Session session;
  fusion::FusionInput input;
  fusion::FusionSummary summary;
  fusion::CalibrationResult calibration;
  TakeState state;
  double seconds = 0.0;
  bool loaded = false;
};

std::string hand_text(const TakeSpec& k) {
  if (!k.hand.empty()) return read_text_file(k.hand);
  return read_session_info(k.session).hand_model;
}

std::string input_key(const Recipe& r, const TakeSpec& k) {
  std::ostringstream o;
  o.precision(17);
  o << kKeyVersion << "|fusion:" << r.fusion_key << "|scope:" << int(r.calibration) << "|name:" << k.name
    << "|subject:" << k.subject << "|split:" << k.split << "|units:" << k.units << "|rate:" << k.marker_rate
    << "|fps:" << k.fps << "|offset:" << k.offset_ms << "|range:" << k.start_s << "," << k.end_s << "|pose:"
    << k.pose_begin_s << "," << k.pose_end_s;
  o << "|markers:" << (k.markers.empty() ? "" : file_hash(k.markers));
  o << "|session:" << (k.session.empty() ? "" : file_hash(k.session));
  o << "|glove:" << (k.glove.empty() ? "" : file_hash(k.glove));
  o << "|hand:" << text_hash(hand_text(k));
  o << "|map:" << (k.map.empty() ? "" : file_hash(k.map));
  return text_hash(o.str());
}

void load_take(const Recipe& recipe, const BuildOptions& bo, Work* w) {
  const auto t0 = std::chrono::steady_clock::now();
  const TakeSpec& k = w->spec;
  try {
    TakeState& st = w->state;
    st.take = k.name;
    st.subject = k.subject;
    st.split = k.split;
    st.session = detail::session_rel(k.name);
    if (!k.session.empty()) {
      w->session = read_session(k.session);
      Session& s = w->session;
      s.fused_angles.clear();
      s.fused_X_WH.clear();
      s.fused_valid.clear();
      s.fused_residual.clear();
      s.pred_angles.clear();
      s.pred_X_WH.clear();
      s.pred_filled.clear();
      s.session = k.name;
      s.subject = k.subject;
      w->model = std::make_unique<HandModel>(
          k.hand.empty() ? HandModel::parse(s.hand_model, k.session + " (attribute hand_model)") : HandModel::load(k.hand));
      st.source = k.session;
      if (!s.time.empty()) {
        st.range_begin_s = s.time.front();
        st.range_end_s = s.time.back();
      }
    } else {
      w->model = std::make_unique<HandModel>(HandModel::load(k.hand));
      fusion::RecordingFiles files;
      files.markers = k.markers;
      files.glove = k.glove;
      files.mapping = k.map;
      fusion::ImportOptions io;
      io.marker_file.units = k.units;
      io.marker_file.rate_hz = k.marker_rate;
      io.start_s = k.start_s;
      io.end_s = k.end_s;
      io.range_name = "'" + k.key + ".start_s' / end_s";
      io.fps = k.fps;
      if (!std::isnan(k.offset_ms)) io.offset_s = k.offset_ms / 1000.0;
      io.subject = k.subject;
      io.session = k.name;
      io.created_by = bo.created_by;
      io.calibration_pose_begin_s = k.pose_begin_s;
      io.calibration_pose_end_s = k.pose_end_s;
      fusion::ImportResult imp = fusion::import_files(files, *w->model, io);
      st.source = k.markers;
      st.range_begin_s = imp.markers_begin_s;
      st.range_end_s = imp.markers_end_s;
      w->session = std::move(imp.session);
    }
    st.source_hash = file_hash(st.source);
    // A declared offset_ms is the glove's clock offset: the session is not searched for another.
    fusion::FusionOptions fo = recipe.fusion;
    if (!std::isnan(k.offset_ms)) fo.estimate_offset = false;
    w->input = fusion::prepare_fusion(w->session, *w->model, fo, k.name, &w->summary);
  } catch (const InputError& e) {
    throw InputError(k.where, "take '" + k.name + "': " + e.what());
  }
  w->loaded = true;
  w->seconds += seconds_since(t0);
}

// Takes of a simulated recipe: the simulator's sessions under DIR/raw (simulated again
// only when the scenario, its minutes or seed changed).
std::vector<TakeSpec> simulated_takes(const Recipe& recipe, const BuildOptions& bo, Recipe* with_subjects) {
  const SimulateSpec& sp = recipe.simulate;
  sim::SimOptions so = sim::load_sim_options(sp.scenario);
  if (!std::isnan(sp.minutes)) sim::scale_dataset(&so, sp.minutes);
  if (sp.seed >= 0) so.seed = uint64_t(sp.seed);
  so.validate();
  std::ostringstream key;
  key.precision(17);
  key << kKeyVersion << "|scenario:" << file_hash(sp.scenario) << "|minutes:" << sp.minutes << "|seed:" << sp.seed
      << "|hand:" << file_hash(so.hand_model_path);
  // The files the scenario reads besides itself (its bases, the gesture library).
  for (const std::string& b : so.bases) key << "|base:" << file_hash(b);
  if (!so.motion.gestures_path.empty() && path_exists(so.motion.gestures_path))
    key << "|gestures:" << file_hash(so.motion.gestures_path);
  const std::string k = text_hash(key.str());
  const fs::path raw = fs::path(bo.out_dir) / "raw";
  const fs::path key_file = fs::path(bo.out_dir) / ".build" / "simulation.key";
  std::error_code ec;
  const bool fresh = path_exists(key_file.string()) && read_text_file(key_file.string()) == k &&
                     path_exists((raw / "manifest.toml").string());
  if (!fresh) {
    claim_out_dir(bo.out_dir, recipe.name);
    const fs::path tmp = fs::path(bo.out_dir) / ".build" / "raw.tmp";
    fs::remove_all(tmp, ec);
    sim::SimRunOptions run;
    run.out_dir = tmp.string();
    run.jobs = bo.jobs;
    run.progress = bo.progress;
    run.created_by = bo.created_by;
    run.manifest_name = recipe.name;
    sim::run_simulation(so, run);
    fs::remove_all(raw, ec);
    fs::rename(tmp, raw, ec);
    FT_CHECK_INPUT(!ec, raw.string(), "cannot move the simulated sessions into place: ", ec.message());
    write_text_file_atomic(key_file.string(), k);
  }
  const Manifest m = read_manifest(raw.string());
  std::vector<TakeSpec> takes;
  for (const ManifestEntry& e : m.sessions) {
    TakeSpec t;
    t.name = fs::path(e.file).stem().string();
    t.session = e.path;
    t.subject = e.subject;
    t.split = e.split;
    t.where = recipe.path + " (simulated session " + e.file + ")";
    t.key = "simulate";
    takes.push_back(t);
    if (!with_subjects->subject(e.subject)) with_subjects->subjects.push_back(SubjectSpec{e.subject, ""});
  }
  with_subjects->allow_subject_overlap = m.allow_subject_overlap;
  return takes;
}

// Removes what a previous build wrote for takes the recipe no longer has.
void remove_stale(const std::string& out_dir, const std::set<std::string>& names) {
  std::error_code ec;
  if (!fs::is_directory(detail::state_dir(out_dir), ec)) return;
  for (const auto& e : fs::directory_iterator(detail::state_dir(out_dir), ec)) {
    if (e.path().extension() != ".toml") continue;
    const std::string take = e.path().stem().string();
    if (names.count(take)) continue;
    const fs::path session = fs::path(out_dir) / detail::session_rel(take);
    fs::remove(session, ec);
    fs::remove(fusion::summary_path(session.string()), ec);
    fs::remove(e.path(), ec);
    log_info("removed take '", take, "' (no longer in the recipe)");
  }
}

Manifest make_manifest(const Recipe& recipe, const std::vector<TakeSpec>& takes) {
  Manifest m;
  m.name = recipe.name;
  m.allow_subject_overlap = recipe.allow_subject_overlap;
  for (const TakeSpec& t : takes) {
    ManifestEntry e;
    e.file = detail::session_rel(t.name);
    e.subject = t.subject;
    e.split = t.split;
    m.sessions.push_back(e);
  }
  return m;
}

bool manifest_matches(const Recipe& recipe, const std::vector<TakeSpec>& takes, const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / "manifest.toml").string();
  if (!path_exists(path)) return false;
  const Manifest want = make_manifest(recipe, takes);
  Manifest have;
  try {
    have = read_manifest(path);
  } catch (const InputError&) {
    return false;
  }
  if (have.name != want.name || have.allow_subject_overlap != want.allow_subject_overlap ||
      have.sessions.size() != want.sessions.size())
    return false;
  for (size_t i = 0; i < want.sessions.size(); ++i) {
    const ManifestEntry &a = want.sessions[i], &b = have.sessions[i];
    if (a.file != b.file || a.subject != b.subject || a.split != b.split) return false;
  }
  return true;
}

void finalize(const Recipe& recipe, const std::vector<TakeSpec>& takes, const BuildOptions& bo, BuildSummary* sum) {
  const Manifest m = make_manifest(recipe, takes);
  sum->manifest_path = (fs::path(bo.out_dir) / "manifest.toml").string();
  write_manifest(sum->manifest_path, m);
  if (bo.card) {
    CardOptions co;
    co.figures = true;
    write_card(bo.out_dir, compute_card(read_manifest(sum->manifest_path)), co);
  }
  sum->finalized = true;
  sum->card = bo.card;
}

bool up_to_date(const std::string& out_dir, const std::string& take, const std::string& key, TakeState* st) {
  if (!detail::read_state(detail::state_path(out_dir, take), st) || st->key != key) return false;
  const fs::path session = fs::path(out_dir) / st->session;
  return path_exists(session.string()) && path_exists(fusion::summary_path(session.string()));
}

// Keys of every take (input key, then the subject's calibration folded in: the keys of the
// takes whose frames calibrate it).
std::vector<std::unique_ptr<Work>> plan(const Recipe& recipe, const std::vector<TakeSpec>& takes, const BuildOptions& bo) {
  std::vector<std::unique_ptr<Work>> work;
  std::set<std::string> with_train;
  for (const TakeSpec& t : takes) {
    auto w = std::make_unique<Work>();
    w->spec = t;
    work.push_back(std::move(w));
    if (t.split == "train") with_train.insert(t.subject);
  }
  detail::parallel_for(int(work.size()), bo.jobs, [&](int i) { work[size_t(i)]->input_key = input_key(recipe, work[size_t(i)]->spec); });
  std::map<std::string, std::string> subject_keys;
  for (const auto& w : work) {
    w->source = recipe.calibration != CalibrationScope::kSubjectTrain || w->spec.split == "train" ||
                !with_train.count(w->spec.subject);
    if (w->source) subject_keys[w->spec.subject] += w->input_key + ",";
  }
  for (size_t i = 0; i < work.size(); ++i) {
    Work& w = *work[i];
    w.key = recipe.calibration != CalibrationScope::kTake ? text_hash(w.input_key + "|" + subject_keys[w.spec.subject])
                                                          : w.input_key;
    w.mine = int(i % size_t(bo.shard_count)) == bo.shard_index - 1;
  }
  return work;
}

// One calibration: the takes whose frames it is solved on, and the takes it is applied to
// besides them ("subject-train": a subject's val and test takes).
struct CalibrationGroup {
  std::vector<Work*> sources, applied;
};

std::string take_list(const std::vector<Work*>& takes, bool with_split) {
  std::string s;
  for (const Work* w : takes) s += (s.empty() ? "" : ", ") + w->spec.name + (with_split ? " (" + w->spec.split + ")" : "");
  return s;
}

// One group per subject with something to do (or per take), its layout checked; with
// calibration = "subject", a warning when it pools train and held-out takes.
std::vector<CalibrationGroup> calibration_groups(const Recipe& recipe, const std::vector<Work*>& load,
                                                 const std::set<std::string>& todo_subjects) {
  std::vector<CalibrationGroup> groups;
  if (recipe.calibration == CalibrationScope::kTake) {
    for (Work* w : load) groups.push_back({{w}, {}});
    return groups;
  }
  for (const std::string& s : todo_subjects) {
    CalibrationGroup g;
    for (Work* w : load)
      if (w->spec.subject == s) (w->source ? g.sources : g.applied).push_back(w);
    std::vector<Work*> train, held_out;
    for (Work* w : g.sources) (w->spec.split == "train" ? train : held_out).push_back(w);
    if (!train.empty() && !held_out.empty())
      log_warn("dataset build: subject '", s, "' is calibrated over its train take(s) ", take_list(train, false),
               " and held-out take(s) ", take_list(held_out, true),
               ", whose frames then shape the train takes' ground truth; calibration = \"subject-train\" calibrates "
               "on the train takes only");
    groups.push_back(std::move(g));
  }
  for (const CalibrationGroup& g : groups) {
    const Work* first = g.sources.front();
    for (const std::vector<Work*>* list : {&g.sources, &g.applied})
      for (const Work* w : *list)
        FT_CHECK_INPUT(w->model->config_text() == first->model->config_text() &&
                           w->input.num_sensors == first->input.num_sensors,
                       w->spec.where, "'", w->spec.key, ".hand': take '", w->spec.name, "' of subject '", w->spec.subject,
                       "' differs from take '", first->spec.name,
                       "' in hand model or glove: one calibration per subject needs one layout (or set calibration = \"take\")");
  }
  return groups;
}

// Solves one group's calibration into its takes; returns the seconds it took.
double calibrate_group(const Recipe& recipe, const CalibrationGroup& g) {
  const auto c0 = std::chrono::steady_clock::now();
  const Work& first = *g.sources.front();
  std::vector<const fusion::FusionInput*> inputs;
  for (const Work* w : g.sources) inputs.push_back(&w->input);
  std::vector<fusion::CalibrationResult> res;
  try {
    res = fusion::calibrate_takes(inputs, *first.model, recipe.fusion);
  } catch (const InputError& e) {
    throw InputError(first.spec.where, "calibration of subject '" + first.spec.subject + "': " + e.what());
  }
  for (Work* w : g.applied) {  // the geometry and scales, none of the source takes' frames
    w->calibration = res.front();
    w->calibration.frames.clear();
    w->calibration.message += " (from the subject's train takes " + take_list(g.sources, false) + ")";
  }
  for (size_t i = 0; i < g.sources.size(); ++i) g.sources[i]->calibration = std::move(res[i]);
  log_info("calibrated ",
           recipe.calibration == CalibrationScope::kTake ? "take '" + first.spec.name + "'" : "subject '" + first.spec.subject + "'",
           " over ", g.sources.size(), " take(s)", g.applied.empty() ? "" : ", applied to " + take_list(g.applied, true),
           ": ", first.calibration.message);
  return seconds_since(c0);
}

}  // namespace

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
    } catch (const InputError& e) {
      throw InputError(w.spec.where, "take '" + w.spec.name + "': " + e.what());
    }
    w.seconds += seconds_since(c0);
    w.state.key = w.key;
    w.state.session_hash = file_hash(out);
    w.state.frames = w.summary.frames;
    w.state.valid_frames = w.summary.valid_frames;
    w.state.seconds = w.seconds;
    detail::write_state(detail::state_path(bo.out_dir, w.spec.name), w.state);  // last: the take is done
    log_info("take '", w.spec.name, "': ", w.summary.frames, " frames, ", w.summary.valid_frames, " valid, ", w.seconds, " s");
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
                      (!bo.card || path_exists((fs::path(bo.out_dir) / "card.json").string()));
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
      if (same_path(d, o.out_dir) || !up_to_date(d, w.spec.name, w.key, &states[i])) continue;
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
      AtomicOutput out(b);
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
