// TrainOptions: defaults, validation rules and the public reading / printing functions. The
// settings themselves are one key table (train_option_table.cpp) read through the typed-field
// engine (option_fields.h).
#include "fingertrack/learn/train_options.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/toml_reader.h"
#include "fingertrack/learn/plot.h"
#include "fingertrack/occlusion/scenario.h"
#include "option_fields.h"

namespace fingertrack::learn {

TrainOptions::TrainOptions() {
  marker.hidden = {200, 150, 200};
  marker.dropout = {0.0, 0.0, 0.0};
  joint.hidden = {200, 200, 200};
  joint.dropout = {0.1, 0.1, 0.0};
  // The reference scaled every angle by the same 180 degrees: one shared output scale.
  joint.shared_output_scale = true;
}

namespace {

void check_net(const NetOptions& n, const std::string& name, const std::string& where) {
  FT_CHECK_INPUT(!n.hidden.empty(), where, name, ".hidden is empty: need at least one hidden layer");
  for (size_t i = 0; i < n.hidden.size(); ++i)
    FT_CHECK_INPUT(n.hidden[i] >= 1 && n.hidden[i] <= 65536, where, name, ".hidden[", i, "] = ",
                   n.hidden[i], ": widths must be in [1, 65536]");
  FT_CHECK_INPUT(n.dropout.size() == n.hidden.size(), where, name, ".dropout has ",
                 n.dropout.size(), " values: expected one per hidden layer (", n.hidden.size(),
                 ")");
  for (size_t i = 0; i < n.dropout.size(); ++i)
    FT_CHECK_INPUT(n.dropout[i] >= 0.0 && n.dropout[i] < 1.0, where, name, ".dropout[", i,
                   "] = ", n.dropout[i], ": must be in [0, 1)");
  FT_CHECK_INPUT(n.std_floor > 0.0 && std::isfinite(n.std_floor), where, name, ".std_floor = ",
                 n.std_floor, ": must be > 0");
}

void check_joint(const JointPredictorOptions& n, const std::string& where) {
  check_net(n, "joint", where);
  // 3 sd (the truncation) stays inside HandShape's (0.5, 2) range.
  for (auto [key, v] : {std::pair<const char*, double>{".length_scale_sd", n.shape.length_scale_sd},
                        {".width_scale_sd", n.shape.width_scale_sd},
                        {".per_finger_scale_sd", n.shape.per_finger_scale_sd}})
    FT_CHECK_INPUT(std::isfinite(v) && v >= 0.0 && v <= 0.15, where, "joint", key, " = ", v,
                   ": must be in [0, 0.15]");
}

void check_marker(const MarkerPredictorOptions& n, const std::string& where) {
  const std::string name = "marker";
  check_net(n, name, where);
  for (int h : n.head)
    FT_CHECK_INPUT(h >= 1 && h <= 65536, where, "marker.head width ", h, ": must be in [1, 65536]");
  const bool sequence = n.kind != runtime::NetKind::kMlp;
  FT_CHECK_INPUT(sequence || n.head.empty(), where,
                 "marker.head is set but marker.kind = \"mlp\" (head is for gru / tcn)");
  FT_CHECK_INPUT(!n.head_sees_inputs || n.kind == runtime::NetKind::kGru, where,
                 "marker.head_sees_inputs = true needs marker.kind = \"gru\" (this one: \"",
                 to_string(n.kind), "\")");
  FT_CHECK_INPUT(!sequence || !n.hidden.empty(), where, "marker.kind = \"", to_string(n.kind),
                 "\" needs at least one recurrent / conv layer (marker.hidden)");
  // Dilations 2^i: 12 layers already see 4096 frames (41 s at 100 Hz).
  FT_CHECK_INPUT(n.kind != runtime::NetKind::kTcn || n.hidden.size() <= 12, where, "marker.kind = \"tcn\" "
                 "with ", n.hidden.size(), " layers (marker.hidden): at most 12 (dilation 2^i)");
  FT_CHECK_INPUT(std::isfinite(n.inputs.time_since_seen_cap_s) &&
                     n.inputs.time_since_seen_cap_s > 0.0f && n.inputs.time_since_seen_cap_s <= 60.0f,
                 where, "marker.time_since_seen_cap_s = ", n.inputs.time_since_seen_cap_s,
                 ": must be in (0, 60]");
  FT_CHECK_INPUT(n.kind != runtime::NetKind::kMlp || !n.inputs.time_since_seen_inputs, where,
                 "marker.time_since_seen_inputs = true needs a sequence marker.kind (\"gru\", \"tcn\"): "
                 "the per-frame training samples have no history");
  FT_CHECK_INPUT(sequence || !n.inputs.hold_hidden_inputs, where,
                 "marker.hold_hidden_inputs = true needs a recurrent marker.kind (\"gru\" or \"tcn\")");
  if (sequence) n.sequence.validate(where);
  n.blend.validate(where);
  FT_CHECK_INPUT(n.val_samples_per_frame >= 1 && n.val_samples_per_frame <= 100, where, name,
                 ".val_samples_per_frame = ", n.val_samples_per_frame, ": must be in [1, 100]");
  const OcclusionOptions& o = n.occlusion;
  FT_CHECK_INPUT(o.min_visible >= 3, where, name, ".occlusion.min_visible = ", o.min_visible,
                 ": the alignment needs at least 3 visible markers");
  FT_CHECK_INPUT(o.max_attempts >= 1, where, name, ".occlusion.max_attempts = ", o.max_attempts,
                 ": must be >= 1");
  if (o.mode == OcclusionMode::kCounts) {
    double total = 0.0;
    for (const auto& [k, w] : o.counts) {
      FT_CHECK_INPUT(w >= 0.0 && std::isfinite(w), where, name, ".occlusion.counts[", k,
                     "] = ", w, ": weights must be >= 0");
      total += w;
    }
    FT_CHECK_INPUT(total > 0.0, where, name,
                   ".occlusion.counts: the weights sum to 0, need at least one positive weight");
  }
}

}  // namespace

using detail::Field;
using detail::FieldType;
using detail::apply_table;
using detail::field_value;
using detail::fields_of;
using detail::index_of;
using detail::occlusion_names;
using detail::set_field;
using detail::target_names;

const char* to_string(TargetSource t) { return target_names()[size_t(t)].c_str(); }
TargetSource parse_target_source(const std::string& text, const std::string& where) {
  return TargetSource(index_of(target_names(), text, "data.targets =", where));
}
const char* to_string(OcclusionMode m) { return occlusion_names()[size_t(m)].c_str(); }
OcclusionMode parse_occlusion_mode(const std::string& text, const std::string& where) {
  return OcclusionMode(index_of(occlusion_names(), text, "marker.occlusion.mode =", where));
}

void BlendCalibrationOptions::validate(const std::string& where) const {
  FT_CHECK_INPUT(!enabled || !scenarios.empty(), where,
                 "marker.blend.scenarios is empty (set marker.blend.enabled = false instead)");
  for (const std::string& s : scenarios) occlusion::parse_scenario(s, where + ": marker.blend.scenarios");
  FT_CHECK_INPUT(min_samples >= 1, where, "marker.blend.min_samples = ", min_samples,
                 ": must be >= 1");
  FT_CHECK_INPUT(std::isfinite(prior_samples) && prior_samples >= 0.0, where,
                 "marker.blend.prior_samples = ", prior_samples, ": must be finite and >= 0");
  FT_CHECK_INPUT(std::isfinite(shift_margin) && shift_margin >= 1.0, where,
                 "marker.blend.shift_margin = ", shift_margin, ": must be finite and >= 1");
}

void SequenceOptions::validate(const std::string& where) const {
  const std::string p = "marker.sequence.";
  FT_CHECK_INPUT(!(length != 0 && length_s != 0.0), where, p, "length = ", length, " and ", p,
                 "length_s = ", length_s, " are both set: give the window in frames or in seconds");
  FT_CHECK_INPUT(!(burn_in != 0 && burn_in_s != 0.0), where, p, "burn_in = ", burn_in, " and ", p,
                 "burn_in_s = ", burn_in_s, " are both set: give the burn-in in frames or in seconds");
  FT_CHECK_INPUT(std::isfinite(length_s) && length_s >= 0.0 && length_s <= 3600.0, where, p,
                 "length_s = ", length_s, ": must be in [0, 3600] s (0: length in frames)");
  FT_CHECK_INPUT(std::isfinite(burn_in_s) && burn_in_s >= 0.0, where, p, "burn_in_s = ", burn_in_s,
                 ": must be >= 0 s");
  if (length_s == 0.0)
    FT_CHECK_INPUT(length >= 2 && length <= 100000, where, p, "length = ", length,
                   ": must be in [2, 100000] frames (or give length_s in seconds)");
  FT_CHECK_INPUT(burn_in >= 0, where, p, "burn_in = ", burn_in, ": must be >= 0");
  // In one unit the burn-in must leave frames with a loss; mixed, after the conversion.
  if (length_s == 0.0 && burn_in_s == 0.0)
    FT_CHECK_INPUT(burn_in < length, where, p, "burn_in = ", burn_in, ": must be in [0, length)");
  if (length_s > 0.0 && burn_in == 0)
    FT_CHECK_INPUT(burn_in_s < length_s, where, p, "burn_in_s = ", burn_in_s,
                   ": must be in [0, length_s)");
  FT_CHECK_INPUT(std::isfinite(max_gap_s) && max_gap_s > 0.0, where, p, "max_gap_s = ", max_gap_s,
                 ": must be > 0");
  double total = 0.0;
  for (auto [key, w] : {std::pair<const char*, double>{"temporal_weight", temporal_weight},
                        {"recorded_weight", recorded_weight},
                        {"per_frame_weight", per_frame_weight},
                        {"none_weight", none_weight}}) {
    FT_CHECK_INPUT(std::isfinite(w) && w >= 0.0, where, p, key, " = ", w, ": must be >= 0");
    total += w;
  }
  FT_CHECK_INPUT(total > 0.0, where, p,
                 "*_weight: the augmentation weights sum to 0, need at least one positive");
  FT_CHECK_INPUT(std::isfinite(max_duration_s) && max_duration_s > 0.0, where, p,
                 "max_duration_s = ", max_duration_s, ": must be > 0");
  FT_CHECK_INPUT(std::isfinite(mean_visible_s) && mean_visible_s > 0.0, where, p,
                 "mean_visible_s = ", mean_visible_s, ": must be > 0");
  FT_CHECK_INPUT(min_visible >= 0, where, p, "min_visible = ", min_visible, ": must be >= 0");
  FT_CHECK_INPUT(std::isfinite(visible_loss_weight) && visible_loss_weight >= 0.0 &&
                     visible_loss_weight <= 1.0,
                 where, p, "visible_loss_weight = ", visible_loss_weight, ": must be in [0, 1]");
  FT_CHECK_INPUT(windows_per_epoch >= 0, where, p, "windows_per_epoch = ", windows_per_epoch,
                 ": must be >= 0 (0 = train frames / length)");
  FT_CHECK_INPUT(val_windows >= 1, where, p, "val_windows = ", val_windows, ": must be >= 1");
}

void TrainOptions::validate(const std::string& where) const {
  FT_CHECK_INPUT(threads >= 1 && threads <= 256, where, "threads = ", threads,
                 ": must be in [1, 256]");
  FT_CHECK_INPUT(data.stride >= 1, where, "data.stride = ", data.stride, ": must be >= 1");
  check_marker(marker, where);
  check_joint(joint, where);
  const TrainerOptions& t = trainer;
  FT_CHECK_INPUT(t.lr > 0.0 && std::isfinite(t.lr), where, "trainer.lr = ", t.lr, ": must be > 0");
  FT_CHECK_INPUT(t.adam_beta1 >= 0.0 && t.adam_beta1 < 1.0, where, "trainer.adam_beta1 = ",
                 t.adam_beta1, ": must be in [0, 1)");
  FT_CHECK_INPUT(t.adam_beta2 >= 0.0 && t.adam_beta2 < 1.0, where, "trainer.adam_beta2 = ",
                 t.adam_beta2, ": must be in [0, 1)");
  FT_CHECK_INPUT(t.adam_eps > 0.0, where, "trainer.adam_eps = ", t.adam_eps, ": must be > 0");
  FT_CHECK_INPUT(t.weight_decay >= 0.0, where, "trainer.weight_decay = ", t.weight_decay,
                 ": must be >= 0");
  FT_CHECK_INPUT(t.batch_size >= 1 && t.batch_size <= 1 << 20, where, "trainer.batch_size = ",
                 t.batch_size, ": must be in [1, 1048576]");
  FT_CHECK_INPUT(t.max_epochs >= 1, where, "trainer.max_epochs = ", t.max_epochs,
                 ": must be >= 1");
  FT_CHECK_INPUT(t.lr_factor > 0.0 && t.lr_factor <= 1.0, where, "trainer.lr_factor = ",
                 t.lr_factor, ": must be in (0, 1]");
  FT_CHECK_INPUT(t.lr_patience >= 1, where, "trainer.lr_patience = ", t.lr_patience,
                 ": must be >= 1");
  FT_CHECK_INPUT(t.min_lr >= 0.0 && t.min_lr <= t.lr, where, "trainer.min_lr = ", t.min_lr,
                 ": must be in [0, trainer.lr]");
  FT_CHECK_INPUT(t.early_stop_patience >= 1, where, "trainer.early_stop_patience = ",
                 t.early_stop_patience, ": must be >= 1");
  FT_CHECK_INPUT(t.parallel_min_batch >= 1, where, "trainer.parallel_min_batch = ",
                 t.parallel_min_batch, ": must be >= 1");
  FT_CHECK_INPUT(t.min_delta >= 0.0, where, "trainer.min_delta = ", t.min_delta,
                 ": must be >= 0");
  const FineTuneOptions& f = fine_tune;
  FT_CHECK_INPUT(std::isfinite(f.lr) && f.lr >= 0.0, where, "fine_tune.lr = ", f.lr,
                 ": must be >= 0 (0 = trainer.lr)");
  FT_CHECK_INPUT(f.lr == 0.0 || f.lr >= t.min_lr, where, "fine_tune.lr = ", f.lr,
                 ": must be >= trainer.min_lr (", t.min_lr, ")");
  FT_CHECK_INPUT(f.freeze_layers >= 0, where, "fine_tune.freeze_layers = ", f.freeze_layers,
                 ": must be >= 0");
  FT_CHECK_INPUT(!f.init.empty() || (f.lr == 0.0 && f.freeze_layers == 0), where,
                 "fine_tune.lr / fine_tune.freeze_layers are set but fine_tune.init is empty "
                 "(give the run to start from: --init RUN)");
  for (const auto& [name, net] : {std::pair<const char*, const NetOptions*>{"marker", &marker},
                                  {"joint", &joint}})
    FT_CHECK_INPUT(f.freeze_layers <= int(net->hidden.size()), where,
                   "fine_tune.freeze_layers = ", f.freeze_layers, ": the ", name, " network has ",
                   net->hidden.size() + 1, " dense layers and at least its output layer must train");
  FT_CHECK_INPUT(!output.plot || !output.python.empty(), where,
                 "output.python is empty while output.plot = true");
}

std::vector<OptionKey> train_option_keys() {
  TrainOptions o;
  std::vector<OptionKey> keys;
  for (const Field& f : fields_of(&o)) keys.push_back({f.key, f.doc});
  return keys;
}

TrainOptions parse_train_options(const std::string& toml_text, const std::string& source) {
  const toml::table t = core::parse_toml_text(toml_text, source);
  TrainOptions o;
  std::vector<Field> fields = fields_of(&o);
  std::set<std::string> set;
  apply_table(fields, t, "", source, &set);
  o.validate(source);
  return o;
}

TrainOptions load_train_options(const std::string& path) {
  return parse_train_options(core::read_text_file(path), path);
}

void set_train_option(TrainOptions* options, const std::string& key, const std::string& value,
                      const std::string& where) {
  std::vector<Field> fields = fields_of(options);
  auto it = std::find_if(fields.begin(), fields.end(), [&](const Field& f) { return f.key == key; });
  FT_CHECK_INPUT(it != fields.end(), where, "unknown option key '", key,
                 "' (see configs/train/reference.toml for the known keys)");
  toml::table t;
  try {
    t = core::parse_toml_text("v = " + value, where);
  } catch (const core::InputError&) {
    // A bare word is a string ("--set data.targets=truth").
    if (it->type != FieldType::kString && it->type != FieldType::kEnum) throw core::InputError(where, "'" + key + "': cannot read '" +
                                                                value + "' as a TOML value");
    t = toml::table{{"v", value}};
  }
  // The value under its own key: the reader names it, and `where` (the copy has no line).
  toml::table one;
  one.insert(key, *t.get("v"));
  core::TomlReader r(one, where, "");
  set_field(*it, r, key);
}

void set_train_option_assignment(TrainOptions* options, const std::string& assignment,
                                 const std::string& where) {
  const size_t eq = assignment.find('=');
  FT_CHECK_INPUT(eq != std::string::npos && eq > 0, where, "'", assignment,
                 "': expected KEY=VALUE, e.g. trainer.lr=3e-4");
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  set_train_option(options, trim(assignment.substr(0, eq)), trim(assignment.substr(eq + 1)), where);
}

TrainOptions resolve_train_options(const std::string& config,
                                   const std::vector<std::string>& overrides) {
  const std::string path = config.empty() ? default_train_config() : config;
  TrainOptions o;
  if (core::path_exists(path)) {
    o = load_train_options(path);
  } else {
    FT_CHECK_INPUT(config.empty(), config, "config file does not exist");
    core::log_warn("reference config ", path, " not found; using the built-in reference defaults");
  }
  // A frames / seconds pair both given on one command line is refused, as in one file.
  std::set<std::string> keys;
  for (const std::string& a : overrides) {
    std::string key = a.substr(0, a.find('='));
    key.erase(key.find_last_not_of(" \t") + 1);
    key.erase(0, key.find_first_not_of(" \t"));
    keys.insert(key);
  }
  for (const Field& f : fields_of(&o))
    FT_CHECK_INPUT(f.partner.empty() || !keys.count(f.key) || !keys.count(f.partner),
                   "command line", "--set ", f.key, " and --set ", f.partner,
                   " are both given: give the one in frames or the one in seconds");
  for (const std::string& a : overrides) set_train_option_assignment(&o, a, "command line");
  // A value refused here may come from the file or from a --set / flag: name both sources.
  const std::string base = config.empty() ? path : config;
  o.validate(overrides.empty() ? base : base + " with the command line's --set / flags");
  return o;
}

std::string get_train_option(const TrainOptions& options, const std::string& key) {
  TrainOptions copy = options;
  for (const Field& f : fields_of(&copy))
    if (f.key == key) return field_value(f);
  throw core::InputError("", "unknown option key '" + key + "'");
}

std::string to_toml(const TrainOptions& options) {
  TrainOptions copy = options;
  std::ostringstream os;
  os << "# fingertrack training configuration (resolved: every key, with its default when\n"
        "# not set). Units: metres and radians.\n";
  std::string section;
  for (const Field& f : fields_of(&copy)) {
    const size_t dot = f.key.rfind('.');
    const std::string sec = dot == std::string::npos ? "" : f.key.substr(0, dot);
    const std::string name = dot == std::string::npos ? f.key : f.key.substr(dot + 1);
    if (sec != section) {
      os << "\n[" << sec << "]\n";
      section = sec;
    }
    os << "# " << f.doc << "\n" << name << " = " << field_value(f) << "\n";
  }
  return os.str();
}

}  // namespace fingertrack::learn
