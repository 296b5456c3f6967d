#include "fingertrack/sim/options.h"

#include <filesystem>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack::sim {
namespace {


std::string resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty()) return p;
  const std::filesystem::path path(p);
  if (path.is_absolute() || base_dir.empty()) return p;
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

// The path keys of one scenario file, resolved against that file's folder (so a base's
// paths stay its own after merging). Values of the wrong type are left for the readers.
void resolve_paths(toml::table& t, const std::string& dir) {
  auto fix = [&](toml::node* n) {
    if (n && n->is_string()) n->as_string()->get() = resolve(dir, n->as_string()->get());
  };
  fix(t.get("hand_model"));
  toml::table* m = t.get_as<toml::table>("motion");
  if (!m) return;
  fix(m->get("gestures"));
  fix(m->get("replay_mapping"));
  if (toml::array* a = m->get_as<toml::array>("replay_bvh"))
    for (toml::node& e : *a) fix(&e);
  if (toml::array* a = m->get_as<toml::array>("sources"))
    for (toml::node& e : *a)
      if (toml::table* st = e.as_table()) fix(st->get("path"));
}

// `over` on top of `base`: tables key by key, anything else (arrays, arrays of tables) replaced.
void merge_over(toml::table& base, const toml::table& over) {
  for (auto&& [k, v] : over) {
    toml::node* b = base.get(k.str());
    if (v.is_table() && b && b->is_table())
      merge_over(*b->as_table(), *v.as_table());
    else
      v.visit([&, &key = k](const auto& x) { base.insert_or_assign(key, x); });
  }
}

// One scenario's table with its base chain merged under it.
toml::table scenario_table(const std::string& text, const std::string& source, const std::string& dir,
                           int depth, std::vector<std::string>* bases) {
  toml::table t = core::parse_toml_text(text, source);
  resolve_paths(t, dir);
  const toml::node* b = t.get("base");
  if (!b) return t;
  const std::string where = core::toml_where(source, b);
  if (!b->is_string()) throw core::InputError(where, "'base' must be a string (the scenario file this one inherits)");
  const std::string path = resolve(dir, b->as_string()->get());
  if (depth >= 8) throw core::InputError(where, "'base' chains more than 8 scenarios (a cycle?)");
  if (!core::path_exists(path)) throw core::InputError(where, "base = '" + b->as_string()->get() + "': no such file (" + path + ")");
  bases->push_back(path);
  toml::table merged = scenario_table(core::read_text_file(path), path,
                                      std::filesystem::path(path).parent_path().string(), depth + 1, bases);
  t.erase("base");
  merge_over(merged, t);
  return merged;
}

Range read_range(core::TomlReader& r, const std::string& key, Range fallback) {
  r.get_range(key, &fallback.lo, &fallback.hi);
  return fallback;
}

void read_dataset(core::TomlReader& r, DatasetOptions& d) {
  d.train_minutes = r.get_double("train_minutes", d.train_minutes);
  d.val_minutes = r.get_double("val_minutes", d.val_minutes);
  d.test_minutes = r.get_double("test_minutes", d.test_minutes);
  d.session_minutes = r.get_double("session_minutes", d.session_minutes);
  d.min_sessions_per_subject = r.get_int32("min_sessions_per_subject", d.min_sessions_per_subject);
  d.train_subjects = r.get_strings("train_subjects", d.train_subjects);
  d.val_subjects = r.get_strings("val_subjects", d.val_subjects);
  d.test_subjects = r.get_strings("test_subjects", d.test_subjects);
  r.finish();
}

void read_motion_sources(core::TomlReader& r, MotionOptions& m) {
  const toml::array* arr = r.array("sources");
  if (!arr) return;
  int i = 0;
  for (const toml::node& n : *arr) {
    const std::string prefix = r.path("sources[" + std::to_string(i++) + "]");
    const toml::table* t = n.as_table();
    if (!t) throw core::InputError(r.file(), "'" + prefix + "' must be a table ([[motion.sources]])");
    core::TomlReader sr(*t, r.file(), prefix);
    MotionSourceOptions o;
    o.kind = sr.get_string("kind", o.kind);
    o.weight = sr.get_double("weight", o.weight);
    o.path = sr.get_string("path", o.path);  // resolved in resolve_paths
    o.time_warp = read_range(sr, "time_warp", o.time_warp);
    o.warp_wobble = sr.get_double("warp_wobble", o.warp_wobble);
    o.noise_deg = sr.get_double("noise_deg", o.noise_deg);
    o.splits = sr.get_strings("splits", o.splits);
    sr.finish();
    m.sources.push_back(o);
  }
}

// A coupling parameter: a number (fixed) or [lo, hi] (drawn per session).
void read_number_or_range(core::TomlReader& r, const toml::table& t, const std::string& key, Range* out) {
  if (t.get(key) && t.get(key)->is_array()) {
    r.get_range(key, &out->lo, &out->hi);
  } else if (r.has(key)) {
    out->lo = out->hi = r.get_double(key, out->lo);
  }
}

// Paths given in the file were resolved against their own file's folder (resolve_paths);
// the default gesture library lies beside the scenario (base_dir).
void read_motion(core::TomlReader& r, const toml::table& t, MotionOptions& m, const std::string& base_dir) {
  m.gestures_path = r.has("gestures") ? r.get_string("gestures", "") : resolve(base_dir, m.gestures_path);
  m.replay_bvh = r.get_strings("replay_bvh", {});
  m.replay_mapping = r.get_string("replay_mapping", m.replay_mapping);
  m.replay_metres_per_unit = r.get_double("replay_metres_per_unit", m.replay_metres_per_unit);
  read_motion_sources(r, m);
  m.gesture_fraction = r.get_double("gesture_fraction", m.gesture_fraction);
  m.transition_s = read_range(r, "transition_s", m.transition_s);
  m.random_hold_s = read_range(r, "random_hold_s", m.random_hold_s);
  m.tremor_deg = r.get_double("tremor_deg", m.tremor_deg);
  m.tremor_hz = r.get_double("tremor_hz", m.tremor_hz);
  for (auto [key, range] : {std::pair{"dip_pip_ratio", &m.dip_pip_ratio},
                            std::pair{"dip_noise_deg", &m.dip_noise_deg},
                            std::pair{"neighbour_coupling", &m.neighbour_coupling},
                            std::pair{"joint_independence", &m.joint_independence},
                            std::pair{"independent_finger", &m.independent_finger},
                            std::pair{"enslaving", &m.enslaving},
                            std::pair{"hyperextension", &m.hyperextension},
                            std::pair{"joint_lag_s", &m.joint_lag_s}})
    read_number_or_range(r, t, key, range);
  if (const toml::array* lim = r.array("limits_deg")) {
    for (const toml::node& e : *lim) {
      const toml::array* a = e.as_array();
      if (!a || a->size() != 3 || !(*a)[0].is_string() || !(*a)[1].is_number() || !(*a)[2].is_number())
        throw core::InputError(core::toml_where(r.file(), &e),
                         "'" + r.path("limits_deg") + "' must be a list of [\"dof pattern\", low, high] (degrees)");
      auto number = [&](size_t k) {
        const toml::node& v = (*a)[k];
        return v.is_integer() ? double(v.as_integer()->get()) : v.as_floating_point()->get();
      };
      m.limits_deg.push_back({(*a)[0].as_string()->get(), number(1), number(2)});
    }
  }
  m.random_curl_max = r.get_double("random_curl_max", m.random_curl_max);
  m.random_spread = r.get_double("random_spread", m.random_spread);
  m.random_twist = r.get_double("random_twist", m.random_twist);
  m.flexion_axis = r.get_string("flexion_axis", m.flexion_axis);
  m.abduction_axis = r.get_string("abduction_axis", m.abduction_axis);
  m.gesture_jitter_deg = r.get_double("gesture_jitter_deg", m.gesture_jitter_deg);
  m.calibration_pose_s = r.get_double("calibration_pose_s", m.calibration_pose_s);
  m.calibration_pose_jitter_deg = r.get_double("calibration_pose_jitter_deg", m.calibration_pose_jitter_deg);
  if (const toml::table* f = r.table("finger_axes")) {
    m.finger_axes.clear();
    core::TomlReader fr(*f, r.file(), r.path("finger_axes"));
    for (auto&& [k, v] : *f) {
      const std::string key(k.str());
      const std::vector<std::string> axes = fr.get_strings(key, {});
      if (axes.size() != 2) fr.fail(key, "must be [\"flexion axis\", \"abduction axis\"]");
      m.finger_axes[key] = {axes[0], axes[1]};
    }
    fr.finish();
  }
  r.finish();
}

void read_wrist(core::TomlReader& r, WristOptions& w) {
  w.volume_center = r.get_vec3("volume_center", w.volume_center);
  w.volume_size = r.get_vec3("volume_size", w.volume_size);
  w.waypoint_interval_s = read_range(r, "waypoint_interval_s", w.waypoint_interval_s);
  w.yaw_deg = read_range(r, "yaw_deg", w.yaw_deg);
  w.pitch_deg = read_range(r, "pitch_deg", w.pitch_deg);
  w.roll_deg = read_range(r, "roll_deg", w.roll_deg);
  w.wobble_mm = r.get_double("wobble_mm", w.wobble_mm);
  w.wobble_deg = r.get_double("wobble_deg", w.wobble_deg);
  r.finish();
}

void read_cameras(core::TomlReader& r, CameraOptions& c) {
  c.fov_deg = r.get_double("fov_deg", c.fov_deg);
  c.range_m = r.get_double("range_m", c.range_m);
  if (const toml::array* rings = r.array("ring")) {
    c.rings.clear();
    int i = 0;
    for (const toml::node& n : *rings) {
      const toml::table* t = n.as_table();
      if (!t) r.fail("ring", "must be an array of tables ([[cameras.ring]])");
      core::TomlReader rr(*t, r.file(), r.path("ring[" + std::to_string(i++) + "]"));
      CameraRing ring;
      ring.count = rr.get_int32("count", ring.count);
      ring.radius = rr.get_double("radius", ring.radius);
      ring.height = rr.get_double("height", ring.height);
      ring.phase_deg = rr.get_double("phase_deg", ring.phase_deg);
      ring.look_at = rr.get_vec3("look_at", ring.look_at);
      rr.finish();
      c.rings.push_back(ring);
    }
  }
  if (const toml::array* cams = r.array("camera")) {
    int i = 0;
    for (const toml::node& n : *cams) {
      const toml::table* t = n.as_table();
      if (!t) r.fail("camera", "must be an array of tables ([[cameras.camera]])");
      core::TomlReader cr(*t, r.file(), r.path("camera[" + std::to_string(i++) + "]"));
      CameraSpec cam;
      cam.position = cr.get_vec3("position", cam.position);
      cam.look_at = cr.get_vec3("look_at", cam.look_at);
      cr.finish();
      c.cameras.push_back(cam);
    }
  }
  r.finish();
}

void read_optics(core::TomlReader& r, OpticsOptions& o) {
  o.occlusion = r.get_bool("occlusion", o.occlusion);
  o.min_cameras = r.get_int32("min_cameras", o.min_cameras);
  o.noise_mm = r.get_double("noise_mm", o.noise_mm);
  o.capsule_scale = r.get_double("capsule_scale", o.capsule_scale);
  o.palm_thickness_mm = r.get_double("palm_thickness_mm", o.palm_thickness_mm);
  o.palm_margin_mm = r.get_double("palm_margin_mm", o.palm_margin_mm);
  o.facing_max_deg = r.get_double("facing_max_deg", o.facing_max_deg);
  o.finger_facing_max_deg = r.get_double("finger_facing_max_deg", o.finger_facing_max_deg);
  o.dropout_rate_hz = r.get_double("dropout_rate_hz", o.dropout_rate_hz);
  o.dropout_mean_s = r.get_double("dropout_mean_s", o.dropout_mean_s);
  r.finish();
}

void read_imu(core::TomlReader& r, ImuOptions& m) {
  m.noise_deg = r.get_double("noise_deg", m.noise_deg);
  m.misalignment_deg = r.get_double("misalignment_deg", m.misalignment_deg);
  m.drift_deg_per_min = r.get_double("drift_deg_per_min", m.drift_deg_per_min);
  m.drift_walk_deg_per_min = r.get_double("drift_walk_deg_per_min", m.drift_walk_deg_per_min);
  m.disturbance_per_min = r.get_double("disturbance_per_min", m.disturbance_per_min);
  m.disturbance_deg = read_range(r, "disturbance_deg", m.disturbance_deg);
  m.disturbance_rise_s = read_range(r, "disturbance_rise_s", m.disturbance_rise_s);
  m.disturbance_hold_s = read_range(r, "disturbance_hold_s", m.disturbance_hold_s);
  m.disturbance_recover_s = read_range(r, "disturbance_recover_s", m.disturbance_recover_s);
  m.heading_offset_deg = r.get_double("heading_offset_deg", m.heading_offset_deg);
  r.finish();
}

SubjectOptions read_subject(core::TomlReader& r) {
  SubjectOptions s;
  s.name = r.get_string("name", "");
  s.length_scale = r.get_double("length_scale", s.length_scale);
  s.width_scale = r.get_double("width_scale", s.width_scale);
  if (const toml::table* f = r.table("finger_scale")) {
    core::TomlReader fr(*f, r.file(), r.path("finger_scale"));
    for (auto&& [k, v] : *f) {
      const std::string key(k.str());
      s.finger_scale[key] = fr.get_double(key, 1.0);
    }
    fr.finish();
  }
  s.marker_jitter_mm = r.get_double("marker_jitter_mm", s.marker_jitter_mm);
  s.glove_misalignment_deg = r.get_double("glove_misalignment_deg", s.glove_misalignment_deg);
  s.glove_length_scale = r.get_double("glove_length_scale", s.glove_length_scale);
  s.glove_width_scale = r.get_double("glove_width_scale", s.glove_width_scale);
  r.finish();
  return s;
}

// Builds "field = value: rule" messages.
class Checker {
 public:
  explicit Checker(std::string where) : where_(std::move(where)) {}
  template <typename T>
  void require(bool ok, const std::string& field, const T& value, const std::string& rule) const {
    if (ok) return;
    std::ostringstream os;
    os << field << " = " << value << ": " << rule;
    throw core::InputError(where_, os.str());
  }
  void range(const Range& r, const std::string& field, double lo, double hi) const {
    std::ostringstream v;
    v << "[" << r.lo << ", " << r.hi << "]";
    require(r.lo <= r.hi && r.lo >= lo && r.hi <= hi, field, v.str(),
            "must be [low, high] with " + num(lo) + " <= low <= high <= " + num(hi));
  }
  static std::string num(double x) {
    std::ostringstream os;
    os << x;
    return os.str();
  }

 private:
  std::string where_;
};

int axis_index(const std::string& a) { return a == "x" ? 0 : a == "y" ? 1 : a == "z" ? 2 : -1; }

// SimOptions::validate by section, in the order of the file (the first failure is reported).
void validate_dataset(const Checker& c, const SimOptions& o) {
  const DatasetOptions& d = o.dataset;
  // Upper bounds keep the session count (minutes / session_minutes) inside an int.
  constexpr double kMaxMinutes = 1e5;  // about 70 days of capture per split
  c.require(d.train_minutes >= 0.0 && d.train_minutes <= kMaxMinutes, "dataset.train_minutes",
            d.train_minutes, "must be in [0, 100000]");
  c.require(d.val_minutes >= 0.0 && d.val_minutes <= kMaxMinutes, "dataset.val_minutes",
            d.val_minutes, "must be in [0, 100000]");
  c.require(d.test_minutes >= 0.0 && d.test_minutes <= kMaxMinutes, "dataset.test_minutes",
            d.test_minutes, "must be in [0, 100000]");
  c.require(d.session_minutes >= 0.01 && d.session_minutes <= 600.0, "dataset.session_minutes",
            d.session_minutes, "must be in [0.01, 600]");
  c.require(d.min_sessions_per_subject >= 1 && d.min_sessions_per_subject <= 1000,
            "dataset.min_sessions_per_subject", d.min_sessions_per_subject,
            "must be in [1, 1000]");
  c.require(d.train_minutes + d.val_minutes + d.test_minutes > 0.0, "dataset.train_minutes",
            d.train_minutes, "and val_minutes, test_minutes: at least one split must have minutes > 0");
  c.require(d.train_minutes == 0.0 || !d.train_subjects.empty(), "dataset.train_subjects", "[]",
            "must name a subject when train_minutes > 0");
  c.require(d.val_minutes == 0.0 || !d.val_subjects.empty(), "dataset.val_subjects", "[]",
            "must name a subject when val_minutes > 0");
  c.require(d.test_minutes == 0.0 || !d.test_subjects.empty(), "dataset.test_subjects", "[]",
            "must name a subject when test_minutes > 0");
  std::set<std::string> seen;
  for (const auto* list : {&d.train_subjects, &d.val_subjects, &d.test_subjects}) {
    for (const std::string& s : *list) {
      c.require(o.subject(s) != nullptr, "dataset subject", s, "is not defined in [[subjects]]");
      c.require(seen.insert(s).second, "dataset subject", s, "appears in more than one split");
    }
  }
}

void validate_motion_sources(const Checker& c, const MotionOptions& m) {
  for (size_t i = 0; i < m.sources.size(); ++i) {
    const MotionSourceOptions& so = m.sources[i];
    const std::string k = "motion.sources[" + std::to_string(i) + "].";
    c.require(so.kind == "generator" || so.kind == "file", k + "kind", so.kind, "must be \"generator\" or \"file\"");
    c.require(so.weight > 0.0, k + "weight", so.weight, "must be > 0");
    c.require(so.kind != "file" || !so.path.empty(), k + "path", "\"\"", "must name a motion file");
    c.require(so.kind != "generator" || so.path.empty(), k + "path", so.path, "is only for kind = \"file\"");
    c.range(so.time_warp, k + "time_warp", 0.25, 4.0);
    c.require(so.warp_wobble >= 0.0 && so.warp_wobble <= 0.5, k + "warp_wobble", so.warp_wobble, "must be in [0, 0.5]");
    c.require(so.noise_deg >= 0.0 && so.noise_deg <= 10.0, k + "noise_deg", so.noise_deg, "must be in [0, 10]");
    for (const std::string& sp : so.splits)
      c.require(sp == "train" || sp == "val" || sp == "test", k + "splits", sp, "must be train, val or test");
  }
}

void validate_motion(const Checker& c, const MotionOptions& m) {
  c.require(m.gesture_fraction >= 0.0 && m.gesture_fraction <= 1.0, "motion.gesture_fraction",
            m.gesture_fraction, "must be in [0, 1]");
  c.require(m.gesture_fraction == 0.0 || !m.gestures_path.empty() || !m.replay_bvh.empty(),
            "motion.gestures", "\"\"", "must name a gesture library when gesture_fraction > 0");
  c.require(m.replay_bvh.empty() || !m.replay_mapping.empty(), "motion.replay_mapping", "\"\"",
            "must name a channel mapping when replay_bvh is set");
  c.require(m.replay_metres_per_unit > 0.0, "motion.replay_metres_per_unit",
            m.replay_metres_per_unit, "must be > 0");
  c.require(m.sources.empty() || m.replay_bvh.empty(), "motion.sources", m.sources.size(),
            "cannot be combined with replay_bvh (give the BVH as a motion file: fingertrack motion import)");
  validate_motion_sources(c, m);
  c.range(m.transition_s, "motion.transition_s", 0.05, 10.0);
  c.range(m.random_hold_s, "motion.random_hold_s", 0.0, 30.0);
  c.require(m.tremor_deg >= 0.0 && m.tremor_deg <= 10.0, "motion.tremor_deg", m.tremor_deg,
            "must be in [0, 10]");
  c.require(m.tremor_hz > 0.0 && m.tremor_hz <= 20.0, "motion.tremor_hz", m.tremor_hz,
            "must be in (0, 20]");
  c.range(m.dip_pip_ratio, "motion.dip_pip_ratio", 0.0, 1.5);
  c.range(m.dip_noise_deg, "motion.dip_noise_deg", 0.0, 30.0);
  c.range(m.neighbour_coupling, "motion.neighbour_coupling", 0.0, 1.0);
  c.range(m.joint_independence, "motion.joint_independence", 0.0, 1.0);
  c.range(m.independent_finger, "motion.independent_finger", 0.0, 1.0);
  c.range(m.enslaving, "motion.enslaving", 0.0, 1.0);
  c.range(m.hyperextension, "motion.hyperextension", 0.0, 1.0);
  c.range(m.joint_lag_s, "motion.joint_lag_s", 0.0, 0.5);
  for (size_t i = 0; i < m.limits_deg.size(); ++i) {
    const MotionOptions::LimitOverride& l = m.limits_deg[i];
    const std::string k = "motion.limits_deg[" + std::to_string(i) + "]";
    c.require(!l.pattern.empty(), k, "\"\"", "the DoF pattern must not be empty");
    c.range(Range{l.lo_deg, l.hi_deg}, k + " ('" + l.pattern + "')", -180.0, 180.0);
  }
  for (auto [name, v] : {std::pair{"motion.random_curl_max", m.random_curl_max},
                         std::pair{"motion.random_spread", m.random_spread},
                         std::pair{"motion.random_twist", m.random_twist}})
    c.require(v >= 0.0 && v <= 1.0, name, v, "must be in [0, 1]");
  c.require(axis_index(m.flexion_axis) >= 0, "motion.flexion_axis", m.flexion_axis,
            "must be \"x\", \"y\" or \"z\"");
  c.require(axis_index(m.abduction_axis) >= 0 && m.abduction_axis != m.flexion_axis,
            "motion.abduction_axis", m.abduction_axis,
            "must be \"x\", \"y\" or \"z\" and differ from flexion_axis");
  for (const auto& [finger, axes] : m.finger_axes)
    c.require(axis_index(axes.first) >= 0 && axis_index(axes.second) >= 0 &&
                  axes.first != axes.second,
              "motion.finger_axes." + finger, "[\"" + axes.first + "\", \"" + axes.second + "\"]",
              "must be two different axes out of \"x\", \"y\", \"z\"");
  c.require(m.gesture_jitter_deg >= 0.0 && m.gesture_jitter_deg <= 30.0,
            "motion.gesture_jitter_deg", m.gesture_jitter_deg, "must be in [0, 30]");
  c.require(m.calibration_pose_s >= 0.0 && m.calibration_pose_s <= 60.0, "motion.calibration_pose_s",
            m.calibration_pose_s, "must be in [0, 60]");
  c.require(m.calibration_pose_jitter_deg >= 0.0 && m.calibration_pose_jitter_deg <= 30.0,
            "motion.calibration_pose_jitter_deg", m.calibration_pose_jitter_deg, "must be in [0, 30]");
}

void validate_wrist(const Checker& c, const WristOptions& w) {
  for (int k = 0; k < 3; ++k)
    c.require(w.volume_size[k] >= 0.0 && w.volume_size[k] <= 10.0, "wrist.volume_size",
              w.volume_size.transpose(), "must be in [0, 10] m per axis");
  c.range(w.waypoint_interval_s, "wrist.waypoint_interval_s", 0.2, 60.0);
  c.range(w.yaw_deg, "wrist.yaw_deg", -180.0, 180.0);
  c.range(w.pitch_deg, "wrist.pitch_deg", -90.0, 90.0);
  c.range(w.roll_deg, "wrist.roll_deg", -180.0, 360.0);
  c.require(w.wobble_mm >= 0.0 && w.wobble_mm <= 200.0, "wrist.wobble_mm", w.wobble_mm,
            "must be in [0, 200]");
  c.require(w.wobble_deg >= 0.0 && w.wobble_deg <= 45.0, "wrist.wobble_deg", w.wobble_deg,
            "must be in [0, 45]");
}

void validate_cameras(const Checker& c, const CameraOptions& cam, const OpticsOptions& optics) {
  int count = int(cam.cameras.size());
  for (size_t i = 0; i < cam.rings.size(); ++i) {
    const CameraRing& r = cam.rings[i];
    const std::string f = "cameras.ring[" + std::to_string(i) + "]";
    c.require(r.count >= 1 && r.count <= 256, f + ".count", r.count, "must be in [1, 256]");
    c.require(r.radius > 0.0 && r.radius <= 50.0, f + ".radius", r.radius, "must be in (0, 50]");
    count += r.count;
  }
  c.require(count >= optics.min_cameras, "cameras", count,
            "cameras in total must be at least optics.min_cameras (" +
                std::to_string(optics.min_cameras) + ")");
  for (size_t i = 0; i < cam.cameras.size(); ++i)
    c.require((cam.cameras[i].look_at - cam.cameras[i].position).norm() > 1e-6,
              "cameras.camera[" + std::to_string(i) + "].look_at", cam.cameras[i].look_at.transpose(),
              "must differ from the camera position");
  c.require(cam.fov_deg > 1.0 && cam.fov_deg < 179.0, "cameras.fov_deg", cam.fov_deg,
            "must be in (1, 179)");
  c.require(cam.range_m > 0.0, "cameras.range_m", cam.range_m, "must be > 0");
}

void validate_optics(const Checker& c, const OpticsOptions& o, double fps) {
  c.require(o.min_cameras >= 1 && o.min_cameras <= 64, "optics.min_cameras", o.min_cameras,
            "must be in [1, 64]");
  c.require(o.noise_mm >= 0.0 && o.noise_mm <= 50.0, "optics.noise_mm", o.noise_mm,
            "must be in [0, 50]");
  c.require(o.capsule_scale >= 0.0 && o.capsule_scale <= 3.0, "optics.capsule_scale",
            o.capsule_scale, "must be in [0, 3]");
  c.require(o.palm_thickness_mm >= 0.0 && o.palm_thickness_mm <= 80.0,
            "optics.palm_thickness_mm", o.palm_thickness_mm, "must be in [0, 80]");
  c.require(o.palm_margin_mm >= 0.0 && o.palm_margin_mm <= 50.0, "optics.palm_margin_mm",
            o.palm_margin_mm, "must be in [0, 50]");
  c.require(o.facing_max_deg > 0.0 && o.facing_max_deg <= 180.0, "optics.facing_max_deg",
            o.facing_max_deg, "must be in (0, 180]");
  c.require(o.finger_facing_max_deg > 0.0 && o.finger_facing_max_deg <= 180.0,
            "optics.finger_facing_max_deg", o.finger_facing_max_deg, "must be in (0, 180]");
  c.require(o.dropout_rate_hz >= 0.0 && o.dropout_rate_hz < fps, "optics.dropout_rate_hz",
            o.dropout_rate_hz, "must be in [0, fps)");
  c.require(o.dropout_mean_s > 0.0 && o.dropout_mean_s <= 60.0, "optics.dropout_mean_s",
            o.dropout_mean_s, "must be in (0, 60]");
}

void validate_imu(const Checker& c, const ImuOptions& i) {
  for (auto [name, v] : {std::pair{"imu.noise_deg", i.noise_deg},
                         std::pair{"imu.misalignment_deg", i.misalignment_deg},
                         std::pair{"imu.drift_deg_per_min", i.drift_deg_per_min},
                         std::pair{"imu.drift_walk_deg_per_min", i.drift_walk_deg_per_min}})
    c.require(v >= 0.0 && v <= 90.0, name, v, "must be in [0, 90]");
  c.require(i.disturbance_per_min >= 0.0 && i.disturbance_per_min <= 60.0,
            "imu.disturbance_per_min", i.disturbance_per_min, "must be in [0, 60]");
  c.range(i.disturbance_deg, "imu.disturbance_deg", -180.0, 180.0);
  c.range(i.disturbance_rise_s, "imu.disturbance_rise_s", 0.01, 600.0);
  c.range(i.disturbance_hold_s, "imu.disturbance_hold_s", 0.0, 600.0);
  c.range(i.disturbance_recover_s, "imu.disturbance_recover_s", 0.01, 600.0);
  c.require(i.heading_offset_deg >= -180.0 && i.heading_offset_deg <= 180.0,
            "imu.heading_offset_deg", i.heading_offset_deg, "must be in [-180, 180]");
}

void validate_subjects(const Checker& c, const std::vector<SubjectOptions>& subjects) {
  c.require(!subjects.empty(), "subjects", "[]", "must define at least one subject");
  std::set<std::string> names;
  for (size_t k = 0; k < subjects.size(); ++k) {
    const SubjectOptions& s = subjects[k];
    const std::string f = "subjects[" + std::to_string(k) + "]";
    c.require(!s.name.empty(), f + ".name", "\"\"", "must be set");
    c.require(s.name.find_first_of("/\\ \t") == std::string::npos, f + ".name", s.name,
              "must not contain slashes or spaces (it names files)");
    c.require(names.insert(s.name).second, f + ".name", s.name, "is defined twice");
    for (auto [name, v] : {std::pair{".length_scale", s.length_scale},
                           std::pair{".width_scale", s.width_scale},
                           std::pair{".glove_length_scale", s.glove_length_scale},
                           std::pair{".glove_width_scale", s.glove_width_scale}})
      c.require(v > 0.5 && v < 2.0, f + name, v, "must be in (0.5, 2)");
    for (const auto& [finger, v] : s.finger_scale)
      c.require(v > 0.5 && v < 2.0, f + ".finger_scale." + finger, v, "must be in (0.5, 2)");
    c.require(s.marker_jitter_mm >= 0.0 && s.marker_jitter_mm <= 20.0, f + ".marker_jitter_mm",
              s.marker_jitter_mm, "must be in [0, 20]");
    c.require(s.glove_misalignment_deg >= 0.0 && s.glove_misalignment_deg <= 45.0,
              f + ".glove_misalignment_deg", s.glove_misalignment_deg, "must be in [0, 45]");
  }
}

}  // namespace

const SubjectOptions* SimOptions::subject(const std::string& name) const {
  for (const SubjectOptions& s : subjects)
    if (s.name == name) return &s;
  return nullptr;
}

void SimOptions::validate() const {
  const Checker c(source.empty() ? "simulator options" : source);
  c.require(fps >= 10.0 && fps <= 1000.0, "fps", fps, "must be in [10, 1000]");
  c.require(!hand_model_path.empty(), "hand_model", "\"\"", "must name a hand model config");
  validate_dataset(c, *this);
  validate_motion(c, motion);
  validate_wrist(c, wrist);
  validate_cameras(c, cameras, optics);
  validate_optics(c, optics, fps);
  validate_imu(c, imu);
  validate_subjects(c, subjects);
}

SimOptions parse_sim_options(const std::string& toml_text, const std::string& source,
                             const std::string& base_dir) {
  SimOptions o;
  const toml::table root = scenario_table(toml_text, source, base_dir, 0, &o.bases);
  core::TomlReader r(root, source, "");
  o.source = source;
  const int64_t seed = r.get_int("seed", int64_t(o.seed));
  if (seed < 0) r.fail("seed", "must be >= 0");
  o.seed = uint64_t(seed);
  o.fps = r.get_double("fps", o.fps);
  o.hand_model_path = r.get_string("hand_model", o.hand_model_path);  // resolved in resolve_paths
  auto section = [&](const char* key, auto&& fn) {
    if (const toml::table* t = r.table(key)) {
      core::TomlReader sr(*t, source, key);
      fn(sr);
    }
  };
  section("dataset", [&](core::TomlReader& s) { read_dataset(s, o.dataset); });
  if (const toml::table* t = r.table("motion")) {
    core::TomlReader sr(*t, source, "motion");
    read_motion(sr, *t, o.motion, base_dir);
  }
  section("wrist", [&](core::TomlReader& s) { read_wrist(s, o.wrist); });
  section("cameras", [&](core::TomlReader& s) { read_cameras(s, o.cameras); });
  section("optics", [&](core::TomlReader& s) { read_optics(s, o.optics); });
  section("imu", [&](core::TomlReader& s) { read_imu(s, o.imu); });
  if (const toml::array* subs = r.array("subjects")) {
    int i = 0;
    for (const toml::node& n : *subs) {
      const toml::table* t = n.as_table();
      if (!t) r.fail("subjects", "must be an array of tables ([[subjects]])");
      core::TomlReader sr(*t, source, "subjects[" + std::to_string(i++) + "]");
      o.subjects.push_back(read_subject(sr));
    }
  }
  r.finish();
  o.validate();
  return o;
}

SimOptions load_sim_options(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_sim_options(core::read_text_file(path), path, dir);
}

}  // namespace fingertrack::sim
