#include "fingertrack/dataset/recipe.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack::dataset {
namespace {

namespace fs = std::filesystem;

const char* const kSplits[] = {"train", "val", "test"};

bool known_split(const std::string& s) {
  return std::find(std::begin(kSplits), std::end(kSplits), s) != std::end(kSplits);
}

// A path key: resolved against the recipe's folder; the file must exist.
std::string read_path(core::TomlReader& r, const std::string& key, const std::string& dir, const std::string& fallback) {
  if (!r.has(key)) return fallback;
  const std::string v = r.get_string(key, "");
  if (v.empty()) return "";
  const fs::path p = fs::path(v).is_absolute() ? fs::path(v) : fs::path(dir) / v;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) r.fail(key, "names '" + v + "', which is not a file (" + p.lexically_normal().string() + ")");
  return p.lexically_normal().string();
}

std::string canonical_or_self(const std::string& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(p, ec);
  return ec ? p : c.string();
}

// Keys a take can have, also accepted by [defaults] (except the per-take ones).
struct Defaults {
  std::string hand, map, units;
  double marker_rate = 0.0, fps = 0.0;
};

void read_fusion(core::TomlReader& r, Recipe* rec) {
  fusion::FusionOptions& o = rec->fusion;
  std::ostringstream key;
  key.precision(17);
  if (r.has("scale_mode"))
    o.calibration.scale_mode = fusion::parse_scale_mode(r.get_string("scale_mode", ""), r.where("scale_mode"));
  o.calibration.num_frames = r.get_int32("calib_frames", o.calibration.num_frames);
  o.calibration.min_frames = std::min(o.calibration.min_frames, o.calibration.num_frames);
  o.calibration.enabled = r.get_bool("calibrate", o.calibration.enabled);
  o.calibration.use_pose = r.get_bool("use_calibration_pose", o.calibration.use_pose);
  o.max_iterations = r.get_int32("iterations", o.max_iterations);
  o.marker_sigma_m = r.get_double("marker_sigma_mm", o.marker_sigma_m * core::kMmPerM) / core::kMmPerM;
  o.marker_loss_scale_m = r.get_double("marker_loss_mm", o.marker_loss_scale_m * core::kMmPerM) / core::kMmPerM;
  o.glove_sigma_rad = r.get_double("glove_sigma_deg", o.glove_sigma_rad * core::kDegPerRad) * core::kRadPerDeg;
  o.compare = r.get_bool("compare", o.compare);
  o.estimate_offset = r.get_bool("estimate_offset", o.estimate_offset);
  r.finish();
  try {
    o.validate();
  } catch (const core::InputError& e) {
    throw core::InputError(r.where(), std::string("[fusion]: ") + e.what());
  }
  key << "scale_mode=" << fusion::to_string(o.calibration.scale_mode) << ";calib_frames=" << o.calibration.num_frames
      << ";calibrate=" << o.calibration.enabled << ";pose=" << o.calibration.use_pose << ";iterations=" << o.max_iterations
      << ";marker_sigma=" << o.marker_sigma_m << ";marker_loss=" << o.marker_loss_scale_m
      << ";glove_sigma=" << o.glove_sigma_rad << ";compare=" << o.compare << ";offset=" << o.estimate_offset;
  rec->fusion_key = key.str();
}

// The recipe-wide keys: calibration scope and [fusion].
void read_scope_and_fusion(core::TomlReader& r, const std::string& path, Recipe* out) {
  Recipe& rec = *out;
  const std::string scope = r.get_string("calibration", "subject");
  bool known_scope = false;
  for (CalibrationScope c : {CalibrationScope::kSubject, CalibrationScope::kTake, CalibrationScope::kSubjectTrain})
    if (scope == to_string(c)) {
      rec.calibration = c;
      known_scope = true;
    }
  if (!known_scope) r.fail("calibration", "must be \"subject\", \"subject-train\" or \"take\", not '" + scope + "'");
  if (const toml::table* t = r.table("fusion")) {
    core::TomlReader fr(*t, path, "fusion");
    read_fusion(fr, &rec);
  } else {
    const toml::table none;
    core::TomlReader fr(none, path, "fusion");
    read_fusion(fr, &rec);
  }
}

Defaults read_defaults(core::TomlReader& r, const std::string& path, const std::string& dir) {
  Defaults d;
  if (const toml::table* t = r.table("defaults")) {
    core::TomlReader dr(*t, path, "defaults");
    d.hand = read_path(dr, "hand", dir, "");
    d.map = read_path(dr, "map", dir, "");
    d.units = dr.get_string("units", "");
    d.marker_rate = dr.get_double("marker_rate", 0.0);
    d.fps = dr.get_double("fps", 0.0);
    dr.finish();
  }
  return d;
}

void read_simulate(core::TomlReader& r, const std::string& path, Recipe* out) {
  Recipe& rec = *out;
  if (const toml::table* t = r.table("simulate")) {
    core::TomlReader sr(*t, path, "simulate");
    rec.simulated = true;
    FT_CHECK_INPUT(sr.has("scenario"), sr.where(), "'simulate.scenario' is missing (the simulator scenario config)");
    rec.simulate.scenario = read_path(sr, "scenario", rec.dir, "");
    rec.simulate.minutes = sr.get_double("minutes", kNaN);
    rec.simulate.seed = sr.get_int("seed", -1);
    if (!std::isnan(rec.simulate.minutes) && !(rec.simulate.minutes > 0)) sr.fail("minutes", "must be > 0");
    if (rec.simulate.seed < -1) sr.fail("seed", "must be >= 0");
    sr.finish();
  }
}

void read_subjects(core::TomlReader& r, const std::string& path, const Defaults& d, Recipe* out) {
  Recipe& rec = *out;
  if (const toml::array* a = r.array("subjects")) {
    for (size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = (*a)[i].as_table();
      const std::string prefix = "subjects[" + std::to_string(i) + "]";
      FT_CHECK_INPUT(t, core::toml_where(path, &(*a)[i]), "'", prefix, "' must be a table ([[subjects]])");
      core::TomlReader sr(*t, path, prefix);
      SubjectSpec s;
      s.name = sr.get_string("name", "");
      if (s.name.empty()) sr.fail("name", "is missing or empty");
      if (rec.subject(s.name)) sr.fail("name", "'" + s.name + "' is declared twice");
      s.hand = read_path(sr, "hand", rec.dir, d.hand);
      sr.finish();
      rec.subjects.push_back(s);
    }
  }
}

// One [[takes]] entry; `names` holds the names of the takes before it.
TakeSpec read_take(const toml::table* t, const std::string& path, const std::string& prefix, const Defaults& d,
                   const Recipe& rec, std::set<std::string>* names_out) {
  std::set<std::string>& names = *names_out;
  core::TomlReader tr(*t, path, prefix);
  TakeSpec k;
  k.where = tr.where();
  k.key = prefix;
  FT_CHECK_INPUT(tr.has("markers"), k.where, "'", prefix, ".markers' is missing (the take's marker file)");
  k.markers = read_path(tr, "markers", rec.dir, "");
  k.glove = read_path(tr, "glove", rec.dir, "");
  k.name = tr.get_string("name", fs::path(k.markers).stem().string());
  if (k.name.empty() || k.name.find_first_of("/\\ \t") != std::string::npos || k.name[0] == '.')
    tr.fail("name", "'" + k.name + "' must be a plain file name (no '/', spaces or leading '.')");
  if (!names.insert(k.name).second)
    tr.fail("name", "'" + k.name + "' is used by another take (give each take its own name)");
  k.subject = tr.get_string("subject", "");
  if (k.subject.empty()) tr.fail("subject", "is missing (a subject declared in [[subjects]])");
  const SubjectSpec* subj = rec.subject(k.subject);
  if (!subj) tr.fail("subject", "'" + k.subject + "' is not declared in [[subjects]]");
  k.split = tr.get_string("split", "");
  if (!known_split(k.split)) tr.fail("split", "must be train, val or test, not '" + k.split + "'");
  k.hand = read_path(tr, "hand", rec.dir, subj->hand.empty() ? d.hand : subj->hand);
  if (k.hand.empty()) tr.fail("hand", "is missing (the hand model config; also settable in [defaults] or [[subjects]])");
  k.map = read_path(tr, "map", rec.dir, d.map);
  k.units = tr.get_string("units", d.units);
  k.marker_rate = tr.get_double("marker_rate", d.marker_rate);
  k.fps = tr.get_double("fps", d.fps);
  k.offset_ms = tr.get_double("offset_ms", kNaN);
  if (k.marker_rate < 0) tr.fail("marker_rate", "must be >= 0");
  if (k.fps < 0 || k.fps > 10000) tr.fail("fps", "must be in [0, 10000] Hz");
  k.start_s = tr.get_double("start_s", kNaN);
  k.end_s = tr.get_double("end_s", kNaN);
  if (!std::isnan(k.start_s) && !std::isnan(k.end_s) && !(k.start_s < k.end_s))
    tr.fail("end_s", "must be after start_s (" + std::to_string(k.start_s) + " s)");
  if (tr.has("calibration_pose")) {
    double lo = kNaN, hi = kNaN;
    tr.get_range("calibration_pose", &lo, &hi);
    if (!(lo < hi)) tr.fail("calibration_pose", "must be [begin_s, end_s] with begin < end");
    k.pose_begin_s = lo;
    k.pose_end_s = hi;
  }
  tr.finish();
  return k;
}

// Time ranges of one marker file may not overlap: the same frames in two sessions would
// be in two splits (or twice in one).
void check_take_overlaps(const Recipe& rec) {
  std::map<std::string, std::vector<const TakeSpec*>> by_file;
  for (const TakeSpec& k : rec.takes) by_file[canonical_or_self(k.markers)].push_back(&k);
  for (auto& [file, list] : by_file) {
    for (size_t i = 0; i < list.size(); ++i) {
      for (size_t j = 0; j < i; ++j) {
        const TakeSpec& a = *list[j];
        const TakeSpec& b = *list[i];
        const double a0 = std::isnan(a.start_s) ? -INFINITY : a.start_s, a1 = std::isnan(a.end_s) ? INFINITY : a.end_s;
        const double b0 = std::isnan(b.start_s) ? -INFINITY : b.start_s, b1 = std::isnan(b.end_s) ? INFINITY : b.end_s;
        if (a0 < b1 && b0 < a1)
          throw core::InputError(b.where, "'" + b.key + ".start_s' / end_s: take '" + b.name + "' overlaps take '" + a.name + "' of the same marker file " +
                                        fs::path(file).filename().string() + " (give disjoint start_s / end_s)");
      }
    }
  }
}

// Leakage: a subject in train and test.
void check_subject_leakage(const Recipe& rec) {
  if (!rec.allow_subject_overlap) {
    for (const TakeSpec& k : rec.takes) {
      if (k.split != "test") continue;
      for (const TakeSpec& o : rec.takes)
        if (o.split == "train" && o.subject == k.subject)
          throw core::InputError(k.where, "'" + k.key + ".split' = test leaks: subject '" + k.subject +
                                        "' is also in train (take '" + o.name + "'); set allow_subject_overlap = true to allow it");
    }
  }
}

}  // namespace

const char* to_string(CalibrationScope scope) {
  switch (scope) {
    case CalibrationScope::kSubject: return "subject";
    case CalibrationScope::kTake: return "take";
    case CalibrationScope::kSubjectTrain: return "subject-train";
  }
  return "?";
}

const SubjectSpec* Recipe::subject(const std::string& name) const {
  for (const SubjectSpec& s : subjects)
    if (s.name == name) return &s;
  return nullptr;
}

Recipe read_recipe(const std::string& path) {
  std::string file = path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) file = (fs::path(path) / "dataset.toml").string();
  FT_CHECK_INPUT(fs::is_regular_file(file, ec), file, "no such recipe (expected a dataset.toml or its folder)");
  return parse_recipe(core::read_text_file(file), file);
}

Recipe parse_recipe(const std::string& text, const std::string& path) {
  const toml::table root = core::parse_toml_text(text, path);
  Recipe rec;
  rec.path = path;
  rec.dir = fs::path(path).parent_path().string();
  if (rec.dir.empty()) rec.dir = ".";
  core::TomlReader r(root, path, "");
  rec.name = r.get_string("name", "");
  if (rec.name.empty()) rec.name = fs::path(rec.dir).filename().string();
  rec.description = r.get_string("description", "");
  rec.allow_subject_overlap = r.get_bool("allow_subject_overlap", false);
  read_scope_and_fusion(r, path, &rec);
  const Defaults d = read_defaults(r, path, rec.dir);
  read_simulate(r, path, &rec);
  read_subjects(r, path, d, &rec);

  const toml::array* takes = r.array("takes");
  if (rec.simulated) {
    FT_CHECK_INPUT(!takes, r.where("takes"), "'takes' and 'simulate' exclude each other: a simulated recipe's takes are the simulator's sessions");
  } else {
    FT_CHECK_INPUT(takes && !takes->empty(), path, "the recipe has no [[takes]] (and no [simulate])");
  }
  std::set<std::string> names;
  for (size_t i = 0; takes && i < takes->size(); ++i) {
    const toml::table* t = (*takes)[i].as_table();
    const std::string prefix = "takes[" + std::to_string(i) + "]";
    FT_CHECK_INPUT(t, core::toml_where(path, &(*takes)[i]), "'", prefix, "' must be a table ([[takes]])");
    rec.takes.push_back(read_take(t, path, prefix, d, rec, &names));
  }
  r.finish();
  check_take_overlaps(rec);
  check_subject_leakage(rec);
  return rec;
}

}  // namespace fingertrack::dataset
