// The key table behind TrainOptions: the TOML reader, --set, to_toml() and the search all
// go through fields_of(), so a setting exists in exactly one place.
#include "fingertrack/learn/train_options.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <utility>
#include <toml++/toml.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/toml_reader.h"
#include "fingertrack/learn/plot.h"
#include "fingertrack/occlusion/scenario.h"

namespace fingertrack {

TrainOptions::TrainOptions() {
  marker.hidden = {200, 150, 200};
  marker.dropout = {0.0, 0.0, 0.0};
  joint.hidden = {200, 200, 200};
  joint.dropout = {0.1, 0.1, 0.0};
  // The reference scaled every angle by the same 180 degrees: one shared output scale.
  joint.shared_output_scale = true;
}

namespace {

// The names of each enum, in the order of its values.
const std::vector<std::string>& target_names() {
  static const std::vector<std::string> n = {"fused", "truth", "none"};
  return n;
}
const std::vector<std::string>& occlusion_names() {
  static const std::vector<std::string> n = {"counts", "recorded", "none"};
  return n;
}
const std::vector<std::string>& activation_names() {
  static const std::vector<std::string> n = {to_string(Activation::kRelu),
                                             to_string(Activation::kLinear)};
  return n;
}

// "\"a\", \"b\" or \"c\"".
std::string choices(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i)
    s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("\"" + names[i] + "\"");
  return s;
}

int index_of(const std::vector<std::string>& names, const std::string& text, const std::string& what,
             const std::string& where) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == text) return int(i);
  throw InputError(where, what + " \"" + text + "\": expected " + choices(names));
}

enum class Kind { kBool, kInt, kUInt64, kDouble, kFloat, kString, kIntList, kDoubleList, kStringList,
                  kCountMap, kEnum };

struct Field {
  std::string key;
  std::string doc;
  Kind kind = Kind::kBool;
  void* ptr = nullptr;
  // kEnum: the names and the value as an index into them.
  const std::vector<std::string>* names = nullptr;
  std::function<int()> get_index;
  std::function<void(int)> set_index;
  // The other key of a frames / seconds pair (marker.sequence.length / length_s): a non-zero
  // value set here clears it.
  std::string partner;
  Kind partner_kind = Kind::kBool;
  void* partner_ptr = nullptr;
};

// The numeric value of an int or double field is not 0.
bool nonzero(Kind kind, const void* ptr) {
  if (kind == Kind::kInt) return *static_cast<const int*>(ptr) != 0;
  if (kind == Kind::kDouble) return *static_cast<const double*>(ptr) != 0.0;
  return false;
}

void clear_value(Kind kind, void* ptr) {
  if (kind == Kind::kInt) *static_cast<int*>(ptr) = 0;
  if (kind == Kind::kDouble) *static_cast<double*>(ptr) = 0.0;
}

// The key table, built section by section in the order the resolved config lists the keys.
struct FieldTable {
  std::vector<Field> f;
  void add(std::string key, Kind kind, void* ptr, std::string doc) {
    Field field;
    field.key = std::move(key);
    field.doc = std::move(doc);
    field.kind = kind;
    field.ptr = ptr;
    f.push_back(std::move(field));
  }
  template <typename E>
  void add_enum(std::string key, E* ptr, const std::vector<std::string>& names, std::string doc) {
    Field field;
    field.key = std::move(key);
    field.doc = std::move(doc);
    field.kind = Kind::kEnum;
    field.ptr = ptr;
    field.names = &names;
    field.get_index = [ptr] { return int(*ptr); };
    field.set_index = [ptr](int i) { *ptr = E(i); };
    f.push_back(std::move(field));
  }
  // The keys every network has (marker. and joint.).
  void add_net(const std::string& p, NetOptions& n) {
    add(p + "hidden", Kind::kIntList, &n.hidden, "hidden layer widths");
    add_enum(p + "activation", &n.activation, activation_names(),
             "hidden activation: \"relu\" or \"linear\" (the output layer is linear)");
    add(p + "dropout", Kind::kDoubleList, &n.dropout,
        "dropout rate after each hidden layer (one per hidden layer, 0 = none)");
    add(p + "normalize", Kind::kBool, &n.normalize,
        "standardize inputs and outputs with train-split statistics");
    add(p + "std_floor", Kind::kDouble, &n.std_floor,
        "smallest standard deviation used for normalization (m or rad)");
    add(p + "shared_output_scale", Kind::kBool, &n.shared_output_scale,
        "one output scale for all outputs (loss = MSE in physical units) instead of one each");
  }
};

void add_top_fields(FieldTable& t, TrainOptions* o) {
  t.add("seed", Kind::kUInt64, &o->seed, "seed of weights, shuffling, augmentation and dropout");
  t.add("threads", Kind::kInt, &o->threads, "torch intra-op threads");
  t.add_enum("data.targets", &o->data.targets, target_names(),
             "\"fused\" (/fused/angles, gated by /fused/valid), \"truth\" (/truth/angles, simulated) "
             "or \"none\" (markers only: the marker predictor alone)");
  t.add("data.stride", Kind::kInt, &o->data.stride, "use every n-th usable frame");
  t.add("data.hand_model", Kind::kString, &o->data.hand_model,
        "hand model config for the template (empty: the sessions' hand_model attribute)");
}

void add_marker_fields(FieldTable& t, MarkerPredictorOptions& m) {
  t.add_enum("marker.kind", &m.kind, net_kind_names(),
             "architecture: \"mlp\" (per-frame autoencoder, reference), \"gru\" (causal "
             "recurrent; hidden = GRU sizes) or \"tcn\" (causal dilated temporal convolution; "
             "hidden = channels, layer i kernel 2 dilation 2^i); gru and tcn always have the mask "
             "and time-since-seen inputs");
  t.add_net("marker.", m);
  t.add("marker.head", Kind::kIntList, &m.head,
        "gru / tcn: dense hidden widths between the last GRU / conv layer and the linear output");
  t.add("marker.head_sees_inputs", Kind::kBool, &m.head_sees_inputs,
        "gru: the head also sees the frame's inputs beside the GRU state (a per-frame path)");
  t.add("marker.mask_inputs", Kind::kBool, &m.inputs.marker_input_mask,
        "append the visibility mask to the marker predictor inputs");
  t.add("marker.align_on_all_visible", Kind::kBool, &m.inputs.align_on_all_visible,
        "align on all visible markers (true, reference) or the visible alignment markers");
  t.add("marker.time_since_seen_inputs", Kind::kBool, &m.inputs.time_since_seen_inputs,
        "append each marker's time since it was last seen (s, capped) to the inputs (gru: always)");
  t.add("marker.hold_hidden_inputs", Kind::kBool, &m.inputs.hold_hidden_inputs,
        "gru: a hidden marker's inputs hold its object-space position when last seen (not 0)");
  t.add("marker.time_since_seen_cap_s", Kind::kFloat, &m.inputs.time_since_seen_cap_s,
        "cap of the time-since-seen inputs (s)");
  t.add("marker.val_samples_per_frame", Kind::kInt, &m.val_samples_per_frame,
        "seeded augmented copies of each validation frame");
  t.add_enum("marker.occlusion.mode", &m.occlusion.mode, occlusion_names(),
             "\"counts\", \"recorded\" (visibility patterns of the training sessions) or \"none\"");
  t.add("marker.occlusion.counts", Kind::kCountMap, &m.occlusion.counts,
        "number of dropped markers = relative weight");
  t.add("marker.occlusion.min_visible", Kind::kInt, &m.occlusion.min_visible,
        "never fewer visible markers than this (>= 3)");
  t.add("marker.occlusion.protected_markers", Kind::kStringList, &m.occlusion.protected_markers,
        "markers never dropped");
  t.add("marker.occlusion.droppable", Kind::kStringList, &m.occlusion.droppable,
        "when non-empty, only these markers may be dropped");
  t.add("marker.occlusion.max_attempts", Kind::kInt, &m.occlusion.max_attempts,
        "draws per sample before dropping fewer markers (degenerate alignments)");
}

void add_blend_fields(FieldTable& t, BlendCalibrationOptions& bl) {
  t.add("marker.blend.enabled", Kind::kBool, &bl.enabled,
        "after training, fit the blend of hidden markers with the affine combination on the val "
        "split (false: the network's estimate alone)");
  t.add("marker.blend.scenarios", Kind::kStringList, &bl.scenarios,
        "occlusion scenarios (evaluate's names) the blend is fitted under");
  t.add("marker.blend.seed", Kind::kUInt64, &bl.seed, "seed of the blend's occlusion masks");
  t.add("marker.blend.min_samples", Kind::kInt, &bl.min_samples,
        "a cell with fewer val samples keeps the affine combination (alpha 0)");
  t.add("marker.blend.prior_samples", Kind::kDouble, &bl.prior_samples,
        "pseudo-samples pulling a marker's alpha towards its cell's alpha over all markers");
  t.add("marker.blend.shift_margin", Kind::kDouble, &bl.shift_margin,
        "how many times the network's val squared error may grow on unfamiliar motion before a "
        "cell's blend loses to the affine combination (1: none)");
}

void add_sequence_fields(FieldTable& t, SequenceOptions& q) {
  std::vector<Field>& f = t.f;
  const size_t length_at = f.size();
  t.add("marker.sequence.length", Kind::kInt, &q.length,
        "gru: frames per training window (0: length_s; set one of the two)");
  t.add("marker.sequence.length_s", Kind::kDouble, &q.length_s,
        "gru: seconds per training window, converted with the sessions' frame rate (0: length)");
  t.add("marker.sequence.burn_in", Kind::kInt, &q.burn_in,
        "gru: first frames of a window without loss (the state warms up; 0: burn_in_s)");
  t.add("marker.sequence.burn_in_s", Kind::kDouble, &q.burn_in_s,
        "gru: first seconds of a window without loss, converted like length_s (0: burn_in)");
  t.add("marker.sequence.max_gap_s", Kind::kDouble, &q.max_gap_s,
        "gru: a longer time gap between frames splits a run (s)");
  t.add("marker.sequence.temporal_weight", Kind::kDouble, &q.temporal_weight,
        "gru: share of windows with temporal occlusion events");
  t.add("marker.sequence.recorded_weight", Kind::kDouble, &q.recorded_weight,
        "gru: share of windows replaying recorded visibility");
  t.add("marker.sequence.per_frame_weight", Kind::kDouble, &q.per_frame_weight,
        "gru: share of windows with per-frame drops (marker.occlusion.counts)");
  t.add("marker.sequence.none_weight", Kind::kDouble, &q.none_weight,
        "gru: share of windows with only the data's own occlusions");
  t.add("marker.sequence.max_duration_s", Kind::kDouble, &q.max_duration_s,
        "gru: temporal occlusions last U(0, max) s");
  t.add("marker.sequence.mean_visible_s", Kind::kDouble, &q.mean_visible_s,
        "gru: mean visible time between a marker's temporal occlusions (s)");
  t.add("marker.sequence.min_visible", Kind::kInt, &q.min_visible,
        "gru: alignment-capable markers the augmentation always leaves visible (as evaluate's)");
  t.add("marker.sequence.visible_loss_weight", Kind::kDouble, &q.visible_loss_weight,
        "gru: loss weight of visible markers (hidden markers weigh 1)");
  t.add("marker.sequence.windows_per_epoch", Kind::kInt, &q.windows_per_epoch,
        "gru: training windows per epoch (0: train frames / length)");
  t.add("marker.sequence.val_windows", Kind::kInt, &q.val_windows,
        "gru: fixed seeded validation windows");
  for (size_t i : {length_at, length_at + 2}) {  // (length, length_s), (burn_in, burn_in_s)
    for (auto [a, b] : {std::pair{i, i + 1}, std::pair{i + 1, i}}) {
      f[a].partner = f[b].key;
      f[a].partner_kind = f[b].kind;
      f[a].partner_ptr = f[b].ptr;
    }
  }
}

void add_joint_fields(FieldTable& t, JointPredictorOptions& j) {
  t.add_net("joint.", j);
  t.add("joint.shape_augment", Kind::kBool, &j.shape.enabled,
        "random hand-shape scaling of the training inputs (per sample and epoch; never on "
        "validation)");
  t.add("joint.length_scale_sd", Kind::kDouble, &j.shape.length_scale_sd,
        "shape_augment: sd of the length factor (along the fingers), in [0, 0.15]");
  t.add("joint.width_scale_sd", Kind::kDouble, &j.shape.width_scale_sd,
        "shape_augment: sd of the palm width factor, in [0, 0.15]");
  t.add("joint.per_finger_scale_sd", Kind::kDouble, &j.shape.per_finger_scale_sd,
        "shape_augment: sd of each finger's own length factor, in [0, 0.15]");
}

void add_trainer_fields(FieldTable& t, TrainOptions* o) {
  t.add("trainer.lr", Kind::kDouble, &o->trainer.lr, "Adam learning rate");
  t.add("trainer.adam_beta1", Kind::kDouble, &o->trainer.adam_beta1, "Adam beta1");
  t.add("trainer.adam_beta2", Kind::kDouble, &o->trainer.adam_beta2, "Adam beta2");
  t.add("trainer.adam_eps", Kind::kDouble, &o->trainer.adam_eps, "Adam epsilon");
  t.add("trainer.weight_decay", Kind::kDouble, &o->trainer.weight_decay, "L2 weight decay");
  t.add("trainer.batch_size", Kind::kInt, &o->trainer.batch_size, "samples per step");
  t.add("trainer.max_epochs", Kind::kInt, &o->trainer.max_epochs, "upper bound on epochs");
  t.add("trainer.lr_factor", Kind::kDouble, &o->trainer.lr_factor,
        "learning rate multiplied by this on a plateau");
  t.add("trainer.lr_patience", Kind::kInt, &o->trainer.lr_patience,
        "epochs without val improvement before the learning rate is reduced");
  t.add("trainer.min_lr", Kind::kDouble, &o->trainer.min_lr, "lower bound on the learning rate");
  t.add("trainer.early_stop_patience", Kind::kInt, &o->trainer.early_stop_patience,
        "epochs without val improvement before training stops");
  t.add("trainer.min_delta", Kind::kDouble, &o->trainer.min_delta,
        "smallest val loss decrease that counts as an improvement");
  t.add("trainer.parallel_min_batch", Kind::kInt, &o->trainer.parallel_min_batch,
        "training batches smaller than this run on one thread (threads is used above and for "
        "evaluation)");
}

void add_fine_tune_and_output_fields(FieldTable& t, TrainOptions* o) {
  t.add("fine_tune.init", Kind::kString, &o->fine_tune.init,
        "run directory whose best weights (and normalization) the networks start from (empty: "
        "random weights; same layout and network shapes; --init)");
  t.add("fine_tune.lr", Kind::kDouble, &o->fine_tune.lr,
        "initial learning rate when fine-tuning (0: trainer.lr)");
  t.add("fine_tune.freeze_layers", Kind::kInt, &o->fine_tune.freeze_layers,
        "fine-tuning: the first N dense layers (from the input) keep the init weights");
  t.add("output.plot", Kind::kBool, &o->output.plot, "write the training-curve PNG");
  t.add("output.python", Kind::kString, &o->output.python, "python with matplotlib");
  t.add("output.plot_script", Kind::kString, &o->output.plot_script,
        "plot script (empty: scripts/plot_training.py among the installed data files)");
  t.add("output.progress", Kind::kBool, &o->output.progress, "show a live progress line");
}

std::vector<Field> fields_of(TrainOptions* o) {
  FieldTable t;
  add_top_fields(t, o);
  add_marker_fields(t, o->marker);
  add_blend_fields(t, o->marker.blend);
  add_sequence_fields(t, o->marker.sequence);
  add_joint_fields(t, o->joint);
  add_trainer_fields(t, o);
  add_fine_tune_and_output_fields(t, o);
  return std::move(t.f);
}

std::string where_of(const std::string& source, const toml::node& node) {
  const auto line = node.source().begin.line;
  return line > 0 ? source + ":" + std::to_string(line) : source;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kBool: return "true or false";
    case Kind::kInt: return "an integer";
    case Kind::kUInt64: return "a non-negative integer";
    case Kind::kDouble: return "a number";
    case Kind::kFloat: return "a number";
    case Kind::kString: return "a string";
    case Kind::kIntList: return "an array of integers";
    case Kind::kDoubleList: return "an array of numbers";
    case Kind::kStringList: return "an array of strings";
    case Kind::kCountMap: return "a table {count = weight}";
    case Kind::kEnum: return "a string";
  }
  return "?";
}

bool number_of(const toml::node& n, double* out) {
  if (auto v = n.as_floating_point()) { *out = v->get(); return true; }
  if (auto v = n.as_integer()) { *out = double(v->get()); return true; }
  return false;
}

void set_field(const Field& f, const toml::node& n, const std::string& where) {
  auto bad = [&]() {
    std::ostringstream os;
    n.visit([&](auto&& v) { os << v; });
    throw InputError(where, "'" + f.key + "' must be " + kind_name(f.kind) + ", got " + os.str());
  };
  switch (f.kind) {
    case Kind::kBool:
      if (!n.is_boolean()) bad();
      *static_cast<bool*>(f.ptr) = n.as_boolean()->get();
      break;
    case Kind::kInt: {
      if (!n.is_integer()) bad();
      const int64_t v = n.as_integer()->get();
      FT_CHECK_INPUT(v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max(),
                     where, "'", f.key, "' = ", v, " is out of range");
      *static_cast<int*>(f.ptr) = int(v);
      break;
    }
    case Kind::kUInt64: {
      if (!n.is_integer() || n.as_integer()->get() < 0) bad();
      *static_cast<uint64_t*>(f.ptr) = uint64_t(n.as_integer()->get());
      break;
    }
    case Kind::kDouble: {
      double v;
      if (!number_of(n, &v)) bad();
      *static_cast<double*>(f.ptr) = v;
      break;
    }
    case Kind::kFloat: {
      double v;
      if (!number_of(n, &v)) bad();
      *static_cast<float*>(f.ptr) = float(v);
      break;
    }
    case Kind::kString:
      if (!n.is_string()) bad();
      *static_cast<std::string*>(f.ptr) = n.as_string()->get();
      break;
    case Kind::kEnum:
      if (!n.is_string()) bad();
      f.set_index(index_of(*f.names, n.as_string()->get(), f.key + " =", where));
      break;
    case Kind::kIntList: {
      const toml::array* a = n.as_array();
      if (!a) bad();
      std::vector<int> v;
      for (const toml::node& e : *a) {
        if (!e.is_integer()) bad();
        v.push_back(int(e.as_integer()->get()));
      }
      *static_cast<std::vector<int>*>(f.ptr) = v;
      break;
    }
    case Kind::kDoubleList: {
      const toml::array* a = n.as_array();
      if (!a) bad();
      std::vector<double> v;
      for (const toml::node& e : *a) {
        double x;
        if (!number_of(e, &x)) bad();
        v.push_back(x);
      }
      *static_cast<std::vector<double>*>(f.ptr) = v;
      break;
    }
    case Kind::kStringList: {
      const toml::array* a = n.as_array();
      if (!a) bad();
      std::vector<std::string> v;
      for (const toml::node& e : *a) {
        if (!e.is_string()) bad();
        v.push_back(e.as_string()->get());
      }
      *static_cast<std::vector<std::string>*>(f.ptr) = v;
      break;
    }
    case Kind::kCountMap: {
      const toml::table* t = n.as_table();
      if (!t) bad();
      std::map<int, double> m;
      for (const auto& [k, v] : *t) {
        const std::string ks(k.str());
        int count = -1;
        try {
          size_t used = 0;
          count = std::stoi(ks, &used);
          if (used != ks.size()) count = -1;
        } catch (const std::exception&) {
          count = -1;
        }
        FT_CHECK_INPUT(count >= 0, where, "'", f.key, "' key '", ks,
                       "' must be a number of dropped markers (0, 1, 2, ...)");
        double w;
        if (!number_of(v, &w)) bad();
        m[count] = w;
      }
      *static_cast<std::map<int, double>*>(f.ptr) = m;
      break;
    }
  }
  if (!f.partner.empty() && nonzero(f.kind, f.ptr)) clear_value(f.partner_kind, f.partner_ptr);
}

std::string fmt_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  std::string s = os.str();
  // TOML needs a decimal point or exponent to read the value back as a float.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string field_value(const Field& f) {
  std::ostringstream os;
  switch (f.kind) {
    case Kind::kBool: os << (*static_cast<bool*>(f.ptr) ? "true" : "false"); break;
    case Kind::kInt: os << *static_cast<int*>(f.ptr); break;
    case Kind::kUInt64: os << *static_cast<uint64_t*>(f.ptr); break;
    case Kind::kDouble: os << fmt_double(*static_cast<double*>(f.ptr)); break;
    case Kind::kFloat: os << fmt_double(double(*static_cast<float*>(f.ptr))); break;
    case Kind::kString: os << quote(*static_cast<std::string*>(f.ptr)); break;
    case Kind::kEnum: os << quote((*f.names)[size_t(f.get_index())]); break;
    case Kind::kIntList: {
      const auto& v = *static_cast<std::vector<int>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
      os << "]";
      break;
    }
    case Kind::kDoubleList: {
      const auto& v = *static_cast<std::vector<double>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << fmt_double(v[i]);
      os << "]";
      break;
    }
    case Kind::kStringList: {
      const auto& v = *static_cast<std::vector<std::string>*>(f.ptr);
      os << "[";
      for (size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << quote(v[i]);
      os << "]";
      break;
    }
    case Kind::kCountMap: {
      const auto& m = *static_cast<std::map<int, double>*>(f.ptr);
      os << "{";
      bool first = true;
      for (const auto& [k, w] : m) {
        os << (first ? " " : ", ") << k << " = " << fmt_double(w);
        first = false;
      }
      os << (m.empty() ? "}" : " }");
      break;
    }
  }
  return os.str();
}

// `set`: keys of frames / seconds pairs given a non-zero value in this file so far.
void apply_table(std::vector<Field>& fields, const toml::table& t, const std::string& prefix,
                 const std::string& source, std::set<std::string>* set) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix + std::string(k.str());
    const std::string where = where_of(source, node);
    auto it = std::find_if(fields.begin(), fields.end(),
                           [&](const Field& f) { return f.key == key; });
    if (it != fields.end()) {
      set_field(*it, node, where + " (" + key + ")");
      if (!it->partner.empty() && nonzero(it->kind, it->ptr)) {
        FT_CHECK_INPUT(!set->count(it->partner), where, "'", key, "' and '", it->partner,
                       "' are both set: give the one in frames or the one in seconds");
        set->insert(key);
      }
      continue;
    }
    const bool is_section =
        std::any_of(fields.begin(), fields.end(),
                    [&](const Field& f) { return f.key.rfind(key + ".", 0) == 0; });
    if (is_section && node.is_table()) {
      apply_table(fields, *node.as_table(), key + ".", source, set);
      continue;
    }
    throw InputError(where, "unknown key '" + key + "' (see configs/train/reference.toml for " +
                                "the known keys)");
  }
}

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
  const bool sequence = n.kind != NetKind::kMlp;
  FT_CHECK_INPUT(sequence || n.head.empty(), where,
                 "marker.head is set but marker.kind = \"mlp\" (head is for gru / tcn)");
  FT_CHECK_INPUT(!n.head_sees_inputs || n.kind == NetKind::kGru, where,
                 "marker.head_sees_inputs = true needs marker.kind = \"gru\" (this one: \"",
                 to_string(n.kind), "\")");
  FT_CHECK_INPUT(!sequence || !n.hidden.empty(), where, "marker.kind = \"", to_string(n.kind),
                 "\" needs at least one recurrent / conv layer (marker.hidden)");
  // Dilations 2^i: 12 layers already see 4096 frames (41 s at 100 Hz).
  FT_CHECK_INPUT(n.kind != NetKind::kTcn || n.hidden.size() <= 12, where, "marker.kind = \"tcn\" "
                 "with ", n.hidden.size(), " layers (marker.hidden): at most 12 (dilation 2^i)");
  FT_CHECK_INPUT(std::isfinite(n.inputs.time_since_seen_cap_s) &&
                     n.inputs.time_since_seen_cap_s > 0.0f && n.inputs.time_since_seen_cap_s <= 60.0f,
                 where, "marker.time_since_seen_cap_s = ", n.inputs.time_since_seen_cap_s,
                 ": must be in (0, 60]");
  FT_CHECK_INPUT(n.kind != NetKind::kMlp || !n.inputs.time_since_seen_inputs, where,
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
  const toml::table t = parse_toml_text(toml_text, source);
  TrainOptions o;
  std::vector<Field> fields = fields_of(&o);
  std::set<std::string> set;
  apply_table(fields, t, "", source, &set);
  o.validate(source);
  return o;
}

TrainOptions load_train_options(const std::string& path) {
  return parse_train_options(read_text_file(path), path);
}

void set_train_option(TrainOptions* options, const std::string& key, const std::string& value,
                      const std::string& where) {
  std::vector<Field> fields = fields_of(options);
  auto it = std::find_if(fields.begin(), fields.end(), [&](const Field& f) { return f.key == key; });
  FT_CHECK_INPUT(it != fields.end(), where, "unknown option key '", key,
                 "' (see configs/train/reference.toml for the known keys)");
  toml::table t;
  try {
    t = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    // A bare word is a string ("--set data.targets=truth").
    if (it->kind != Kind::kString && it->kind != Kind::kEnum) throw InputError(where, "'" + key + "': cannot read '" +
                                                                value + "' as a TOML value");
    t = toml::table{{"v", value}};
  }
  set_field(*it, *t.get("v"), where + " (" + key + ")");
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
  if (path_exists(path)) {
    o = load_train_options(path);
  } else {
    FT_CHECK_INPUT(config.empty(), config, "config file does not exist");
    log_warn("reference config ", path, " not found; using the built-in reference defaults");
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
  o.validate(config.empty() ? "command line" : config);
  return o;
}

std::string get_train_option(const TrainOptions& options, const std::string& key) {
  TrainOptions copy = options;
  for (const Field& f : fields_of(&copy))
    if (f.key == key) return field_value(f);
  throw InputError("", "unknown option key '" + key + "'");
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

}  // namespace fingertrack
