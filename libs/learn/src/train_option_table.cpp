// The key table behind TrainOptions: the TOML reader, --set, to_toml() and the search all
// go through fields_of(), so a setting exists in exactly one place.
#include <string>
#include <utility>
#include <vector>

#include "option_fields.h"

namespace fingertrack::learn::detail {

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
  static const std::vector<std::string> n = {to_string(runtime::Activation::kRelu),
                                             to_string(runtime::Activation::kLinear)};
  return n;
}

namespace {

// The key table, built section by section in the order the resolved config lists the keys.
struct FieldTable {
  std::vector<Field> f;
  void add(std::string key, FieldType type, void* ptr, std::string doc) {
    Field field;
    field.key = std::move(key);
    field.doc = std::move(doc);
    field.type = type;
    field.ptr = ptr;
    f.push_back(std::move(field));
  }
  template <typename E>
  void add_enum(std::string key, E* ptr, const std::vector<std::string>& names, std::string doc) {
    Field field;
    field.key = std::move(key);
    field.doc = std::move(doc);
    field.type = FieldType::kEnum;
    field.ptr = ptr;
    field.names = &names;
    field.get_index = [ptr] { return int(*ptr); };
    field.set_index = [ptr](int i) { *ptr = E(i); };
    f.push_back(std::move(field));
  }
  // The keys every network has (marker. and joint.).
  void add_net(const std::string& p, NetOptions& n) {
    add(p + "hidden", FieldType::kIntList, &n.hidden, "hidden layer widths");
    add_enum(p + "activation", &n.activation, activation_names(),
             "hidden activation: \"relu\" or \"linear\" (the output layer is linear)");
    add(p + "dropout", FieldType::kDoubleList, &n.dropout,
        "dropout rate after each hidden layer (one per hidden layer, 0 = none)");
    add(p + "normalize", FieldType::kBool, &n.normalize,
        "standardize inputs and outputs with train-split statistics");
    add(p + "std_floor", FieldType::kDouble, &n.std_floor,
        "smallest standard deviation used for normalization (m or rad)");
    add(p + "shared_output_scale", FieldType::kBool, &n.shared_output_scale,
        "one output scale for all outputs (loss = MSE in physical units) instead of one each");
  }
};

void add_top_fields(FieldTable& t, TrainOptions* o) {
  t.add("seed", FieldType::kUInt64, &o->seed, "seed of weights, shuffling, augmentation and dropout");
  t.add("threads", FieldType::kInt, &o->threads, "torch intra-op threads");
  t.add_enum("data.targets", &o->data.targets, target_names(),
             "\"fused\" (/fused/angles, gated by /fused/valid), \"truth\" (/truth/angles, simulated) "
             "or \"none\" (markers only: the marker predictor alone)");
  t.add("data.stride", FieldType::kInt, &o->data.stride, "use every n-th usable frame");
  t.add("data.hand_model", FieldType::kString, &o->data.hand_model,
        "hand model config for the template (empty: the sessions' hand_model attribute)");
}

void add_marker_fields(FieldTable& t, MarkerPredictorOptions& m) {
  t.add_enum("marker.kind", &m.kind, runtime::net_kind_names(),
             "architecture: \"mlp\" (per-frame autoencoder, reference), \"gru\" (causal "
             "recurrent; hidden = GRU sizes) or \"tcn\" (causal dilated temporal convolution; "
             "hidden = channels, layer i kernel 2 dilation 2^i); gru and tcn always have the mask "
             "and time-since-seen inputs");
  t.add_net("marker.", m);
  t.add("marker.head", FieldType::kIntList, &m.head,
        "gru / tcn: dense hidden widths between the last GRU / conv layer and the linear output");
  t.add("marker.head_sees_inputs", FieldType::kBool, &m.head_sees_inputs,
        "gru: the head also sees the frame's inputs beside the GRU state (a per-frame path)");
  t.add("marker.mask_inputs", FieldType::kBool, &m.inputs.marker_input_mask,
        "append the visibility mask to the marker predictor inputs");
  t.add("marker.align_on_all_visible", FieldType::kBool, &m.inputs.align_on_all_visible,
        "align on all visible markers (true, reference) or the visible alignment markers");
  t.add("marker.time_since_seen_inputs", FieldType::kBool, &m.inputs.time_since_seen_inputs,
        "append each marker's time since it was last seen (s, capped) to the inputs (gru: always)");
  t.add("marker.hold_hidden_inputs", FieldType::kBool, &m.inputs.hold_hidden_inputs,
        "gru: a hidden marker's inputs hold its object-space position when last seen (not 0)");
  t.add("marker.time_since_seen_cap_s", FieldType::kFloat, &m.inputs.time_since_seen_cap_s,
        "cap of the time-since-seen inputs (s)");
  t.add("marker.val_samples_per_frame", FieldType::kInt, &m.val_samples_per_frame,
        "seeded augmented copies of each validation frame");
  t.add_enum("marker.occlusion.mode", &m.occlusion.mode, occlusion_names(),
             "\"counts\", \"recorded\" (visibility patterns of the training sessions) or \"none\"");
  t.add("marker.occlusion.counts", FieldType::kCountMap, &m.occlusion.counts,
        "number of dropped markers = relative weight");
  t.add("marker.occlusion.min_visible", FieldType::kInt, &m.occlusion.min_visible,
        "never fewer visible markers than this (>= 3)");
  t.add("marker.occlusion.protected_markers", FieldType::kStringList, &m.occlusion.protected_markers,
        "markers never dropped");
  t.add("marker.occlusion.droppable", FieldType::kStringList, &m.occlusion.droppable,
        "when non-empty, only these markers may be dropped");
  t.add("marker.occlusion.max_attempts", FieldType::kInt, &m.occlusion.max_attempts,
        "draws per sample before dropping fewer markers (degenerate alignments)");
}

void add_blend_fields(FieldTable& t, BlendCalibrationOptions& bl) {
  t.add("marker.blend.enabled", FieldType::kBool, &bl.enabled,
        "after training, fit the blend of hidden markers with the affine combination on the val "
        "split (false: the network's estimate alone)");
  t.add("marker.blend.scenarios", FieldType::kStringList, &bl.scenarios,
        "occlusion scenarios (evaluate's names) the blend is fitted under");
  t.add("marker.blend.seed", FieldType::kUInt64, &bl.seed, "seed of the blend's occlusion masks");
  t.add("marker.blend.min_samples", FieldType::kInt, &bl.min_samples,
        "a cell with fewer val samples keeps the affine combination (alpha 0)");
  t.add("marker.blend.prior_samples", FieldType::kDouble, &bl.prior_samples,
        "pseudo-samples pulling a marker's alpha towards its cell's alpha over all markers");
  t.add("marker.blend.shift_margin", FieldType::kDouble, &bl.shift_margin,
        "how many times the network's val squared error may grow on unfamiliar motion before a "
        "cell's blend loses to the affine combination (1: none)");
}

void add_sequence_fields(FieldTable& t, SequenceOptions& q) {
  std::vector<Field>& f = t.f;
  const size_t length_at = f.size();
  t.add("marker.sequence.length", FieldType::kInt, &q.length,
        "gru: frames per training window (0: length_s; set one of the two)");
  t.add("marker.sequence.length_s", FieldType::kDouble, &q.length_s,
        "gru: seconds per training window, converted with the sessions' frame rate (0: length)");
  t.add("marker.sequence.burn_in", FieldType::kInt, &q.burn_in,
        "gru: first frames of a window without loss (the state warms up; 0: burn_in_s)");
  t.add("marker.sequence.burn_in_s", FieldType::kDouble, &q.burn_in_s,
        "gru: first seconds of a window without loss, converted like length_s (0: burn_in)");
  t.add("marker.sequence.max_gap_s", FieldType::kDouble, &q.max_gap_s,
        "gru: a longer time gap between frames splits a run (s)");
  t.add("marker.sequence.temporal_weight", FieldType::kDouble, &q.temporal_weight,
        "gru: share of windows with temporal occlusion events");
  t.add("marker.sequence.recorded_weight", FieldType::kDouble, &q.recorded_weight,
        "gru: share of windows replaying recorded visibility");
  t.add("marker.sequence.per_frame_weight", FieldType::kDouble, &q.per_frame_weight,
        "gru: share of windows with per-frame drops (marker.occlusion.counts)");
  t.add("marker.sequence.none_weight", FieldType::kDouble, &q.none_weight,
        "gru: share of windows with only the data's own occlusions");
  t.add("marker.sequence.max_duration_s", FieldType::kDouble, &q.max_duration_s,
        "gru: temporal occlusions last U(0, max) s");
  t.add("marker.sequence.mean_visible_s", FieldType::kDouble, &q.mean_visible_s,
        "gru: mean visible time between a marker's temporal occlusions (s)");
  t.add("marker.sequence.min_visible", FieldType::kInt, &q.min_visible,
        "gru: alignment-capable markers the augmentation always leaves visible (as evaluate's)");
  t.add("marker.sequence.visible_loss_weight", FieldType::kDouble, &q.visible_loss_weight,
        "gru: loss weight of visible markers (hidden markers weigh 1)");
  t.add("marker.sequence.windows_per_epoch", FieldType::kInt, &q.windows_per_epoch,
        "gru: training windows per epoch (0: train frames / length)");
  t.add("marker.sequence.val_windows", FieldType::kInt, &q.val_windows,
        "gru: fixed seeded validation windows");
  for (size_t i : {length_at, length_at + 2}) {  // (length, length_s), (burn_in, burn_in_s)
    for (auto [a, b] : {std::pair{i, i + 1}, std::pair{i + 1, i}}) {
      f[a].partner = f[b].key;
      f[a].partner_type = f[b].type;
      f[a].partner_ptr = f[b].ptr;
    }
  }
}

void add_joint_fields(FieldTable& t, JointPredictorOptions& j) {
  t.add_net("joint.", j);
  t.add("joint.shape_augment", FieldType::kBool, &j.shape.enabled,
        "random hand-shape scaling of the training inputs (per sample and epoch; never on "
        "validation)");
  t.add("joint.length_scale_sd", FieldType::kDouble, &j.shape.length_scale_sd,
        "shape_augment: sd of the length factor (along the fingers), in [0, 0.15]");
  t.add("joint.width_scale_sd", FieldType::kDouble, &j.shape.width_scale_sd,
        "shape_augment: sd of the palm width factor, in [0, 0.15]");
  t.add("joint.per_finger_scale_sd", FieldType::kDouble, &j.shape.per_finger_scale_sd,
        "shape_augment: sd of each finger's own length factor, in [0, 0.15]");
}

void add_trainer_fields(FieldTable& t, TrainOptions* o) {
  t.add("trainer.lr", FieldType::kDouble, &o->trainer.lr, "Adam learning rate");
  t.add("trainer.adam_beta1", FieldType::kDouble, &o->trainer.adam_beta1, "Adam beta1");
  t.add("trainer.adam_beta2", FieldType::kDouble, &o->trainer.adam_beta2, "Adam beta2");
  t.add("trainer.adam_eps", FieldType::kDouble, &o->trainer.adam_eps, "Adam epsilon");
  t.add("trainer.weight_decay", FieldType::kDouble, &o->trainer.weight_decay, "L2 weight decay");
  t.add("trainer.batch_size", FieldType::kInt, &o->trainer.batch_size, "samples per step");
  t.add("trainer.max_epochs", FieldType::kInt, &o->trainer.max_epochs, "upper bound on epochs");
  t.add("trainer.lr_factor", FieldType::kDouble, &o->trainer.lr_factor,
        "learning rate multiplied by this on a plateau");
  t.add("trainer.lr_patience", FieldType::kInt, &o->trainer.lr_patience,
        "epochs without val improvement before the learning rate is reduced");
  t.add("trainer.min_lr", FieldType::kDouble, &o->trainer.min_lr, "lower bound on the learning rate");
  t.add("trainer.early_stop_patience", FieldType::kInt, &o->trainer.early_stop_patience,
        "epochs without val improvement before training stops");
  t.add("trainer.min_delta", FieldType::kDouble, &o->trainer.min_delta,
        "smallest val loss decrease that counts as an improvement");
  t.add("trainer.parallel_min_batch", FieldType::kInt, &o->trainer.parallel_min_batch,
        "training batches smaller than this run on one thread (threads is used above and for "
        "evaluation)");
}

void add_fine_tune_and_output_fields(FieldTable& t, TrainOptions* o) {
  t.add("fine_tune.init", FieldType::kString, &o->fine_tune.init,
        "run directory whose best weights (and normalization) the networks start from (empty: "
        "random weights; same layout and network shapes; --init)");
  t.add("fine_tune.lr", FieldType::kDouble, &o->fine_tune.lr,
        "initial learning rate when fine-tuning (0: trainer.lr)");
  t.add("fine_tune.freeze_layers", FieldType::kInt, &o->fine_tune.freeze_layers,
        "fine-tuning: the first N dense layers (from the input) keep the init weights");
  t.add("output.plot", FieldType::kBool, &o->output.plot, "write the training-curve PNG");
  t.add("output.python", FieldType::kString, &o->output.python, "python with matplotlib");
  t.add("output.plot_script", FieldType::kString, &o->output.plot_script,
        "plot script (empty: scripts/plot_training.py among the installed data files)");
  t.add("output.progress", FieldType::kBool, &o->output.progress, "show a live progress line");
}

}  // namespace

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

}  // namespace fingertrack::learn::detail
