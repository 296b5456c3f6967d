#pragma once
// Training options: one struct, bound to the TOML config (configs/train/*.toml) and to the
// command line through ONE table of keys (train_option_keys()): a key such as
// "trainer.lr" is read from the file, set by `--set trainer.lr=3e-4` or by a dedicated
// flag (--threads -> "threads"), and written back by to_toml(). Defaults here are the
// reference configuration (Pavllo et al. 2018; configs/train/reference.toml says the same).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::learn {

// String-coded choices of the config: parse / to_string use the one list of names each.
enum class TargetSource {
  kFused,  // "fused": targets from /fused/angles, frames gated by /fused/valid (recorded data)
  kTruth,  // "truth": /truth/angles (simulated sessions; every frame counts as valid)
  kNone,   // "none": no angles (marker-only datasets): every complete marker frame counts;
           //         only the marker predictor can be trained (`--model marker`)
};
const char* to_string(TargetSource t);
// Throws InputError(where, ...) naming the text and the expected names.
TargetSource parse_target_source(const std::string& text, const std::string& where);

enum class OcclusionMode {
  kCounts,    // "counts": drop k whole markers, k drawn from `counts`
  kRecorded,  // "recorded": a visibility pattern drawn from the recorded /markers/visible of
              //             the training sessions (patterns that occlude nothing are left out)
  kNone,      // "none": no augmentation (the marker predictor then only learns the identity)
};
const char* to_string(OcclusionMode m);
OcclusionMode parse_occlusion_mode(const std::string& text, const std::string& where);

struct DataOptions {
  TargetSource targets = TargetSource::kFused;
  // Use every n-th usable frame (1 = all). Neighbouring frames at 60 Hz are near copies.
  int stride = 1;
  // Hand model config (template, alignment markers) when the sessions carry none in their
  // hand_model attribute, or to override it. Empty: the first train session's attribute.
  std::string hand_model;
};

struct OcclusionOptions {
  OcclusionMode mode = OcclusionMode::kCounts;
  // Number of dropped markers -> relative weight (normalized when used).
  std::map<int, double> counts = {{1, 0.70}, {2, 0.17}, {3, 0.08}, {4, 0.05}};
  // Never leave fewer visible markers than this (the alignment needs 3 non-collinear).
  int min_visible = 3;
  // Markers never dropped (names). Empty: none.
  std::vector<std::string> protected_markers;
  // When non-empty, only these markers may be dropped.
  std::vector<std::string> droppable;
  // Draws per sample before giving up on a degenerate alignment and dropping fewer.
  int max_attempts = 20;
};

// Joint predictor only: random subject proportions applied to the training inputs, per
// sample and per epoch (the joint angles are unchanged by a change of bone lengths). The
// geometry is HandModel::with_shape's (hand_model.h, HandShape): in object space (wrist at
// the origin), palm markers get their length-axis component scaled by a length factor and
// their width-axis component by a width factor; finger markers keep that palm scaling at
// their finger's root joint (MCP / thumb CMC) and the part beyond it is scaled by length *
// per-finger factor. The scaled frame is re-aligned on the alignment markers, as the
// runtime aligns a real hand of those proportions. Factors are 1 + sd * N(0, 1), the
// normal truncated at 3 sd. Off by default (reference behaviour).
struct ShapeAugmentOptions {
  bool enabled = false;
  // The simulated subjects span length 0.90-1.10, width 0.92-1.08 and per-finger
  // 0.96-1.04 (configs/sim/default.toml): these defaults cover that spread within ~2 sd.
  double length_scale_sd = 0.05;
  double width_scale_sd = 0.04;
  double per_finger_scale_sd = 0.02;
};

// Layer settings, the same for both networks (the marker net's kind and its own
// hyperparameters: MarkerPredictorOptions).
struct NetOptions {
  std::vector<int> hidden;          // hidden layer widths (gru: GRU hidden sizes; tcn: channels)
  runtime::Activation activation = runtime::Activation::kRelu;  // hidden layers; the output is linear
  std::vector<double> dropout;      // per hidden layer, after its activation (0 = none)
  // Standardize inputs and outputs with train-split statistics (stored with the model).
  bool normalize = true;
  // Standard deviations below this (model units: m, rad) are raised to it, so nearly
  // constant features (alignment markers aligned on themselves) are not blown up.
  double std_floor = 0.005;
  // With normalize: one output scale shared by every output (the RMS of their standard
  // deviations) instead of one per output, so the loss weighs every output alike - the MSE
  // of the physical units that the metrics report (the reference scaled all its angles by the
  // same 180 degrees). Per-output scales give small-range outputs (abduction, twist) a
  // larger share of the loss and of the early-stopping criterion.
  bool shared_output_scale = false;
};

// Training sequences of a recurrent marker predictor (learn/sequence.h builds them).
struct SequenceOptions {
  // Window length and burn-in (the first frames of a window, without loss), in frames or in
  // seconds: the seconds are converted with the sessions' frame rate when training starts
  // (round(s * fps); sequence_options_in_frames, learn/sequence.h). One key of each pair: setting
  // one clears the other, and one config file (or command line) setting both is refused.
  // 0 = not set (for the burn-in: none).
  int length = 64;                   // frames per window, including burn-in
  int burn_in = 8;                   // first frames of a window without loss
  double length_s = 0.0;             // seconds per window, including burn-in
  double burn_in_s = 0.0;            // seconds at the start of a window without loss
  double max_gap_s = 1.0;            // a longer time gap splits a run (the runtime resets)
  // Mixture of augmentations: each window draws one kind with these weights.
  double temporal_weight = 0.6, recorded_weight = 0.0, per_frame_weight = 0.3, none_weight = 0.1;
  double max_duration_s = 3.0;       // temporal: occlusion durations U(0, max)
  double mean_visible_s = 1.0;       // temporal: mean visible gap between a marker's occlusions
  int min_visible = 3;               // alignment-capable markers always left visible
  // Loss weight of the markers the network sees (their output is not used by the runtime,
  // which shows the observation; a small weight keeps the output near them), relative to 1
  // for the hidden markers whose position is known.
  double visible_loss_weight = 0.1;
  int windows_per_epoch = 0;         // 0: train frames / length
  int val_windows = 256;             // fixed, seeded validation windows
  // Throws InputError(where, ...) naming the field, its value and the rule.
  void validate(const std::string& where) const;
};

// The classical blend fitted after the marker predictor (learn/classical_blend.h; config
// keys marker.blend.*).
struct BlendCalibrationOptions {
  // Off: the model file has no blend, hidden markers are the network's estimate ("direct").
  bool enabled = true;
  // Occlusion scenarios (evaluate's names) the tracker runs under on the val split.
  std::vector<std::string> scenarios = {"reference-mix", "temporal-0-3s", "recorded"};
  uint64_t seed = 1001;        // of the scenario masks (evaluate's default seed is 1)
  int min_samples = 50;        // a cell pooled over markers with fewer samples gets alpha 0
  double prior_samples = 50.0; // pseudo-samples pulling a marker's alpha to its cell's
  // The network's squared error may grow this many times over its val figure (motion unlike
  // the training data) before a cell's blend loses to the affine combination (1: no margin).
  double shift_margin = 4.0;
  // Throws InputError(where, ...) naming the field, its value and the rule.
  void validate(const std::string& where) const;
};

// The marker predictor (autoencoder).
struct MarkerPredictorOptions : NetOptions {
  // Architecture ("mlp", "gru" or "tcn"; the joint predictor is an mlp). gru: `hidden` are the
  // GRU layers' hidden sizes; tcn: the causal conv layers' channels (layer i: kernel
  // kTcnKernel, dilation 2^i). Both: `head` the dense layers between the last GRU / conv layer
  // and the linear output, and the marker inputs always carry the mask and the time since seen.
  // Each kind reads its own hyperparameters from here into its spec (model_spec.h, KindSpec).
  runtime::NetKind kind = runtime::NetKind::kMlp;
  std::vector<int> head;            // gru / tcn only: dense hidden widths after those layers
  // gru only: the head's first layer also sees this frame's (normalized) inputs beside the
  // last GRU layer's state: a per-frame path next to the recurrent one.
  bool head_sees_inputs = false;
  // Config keys marker.mask_inputs (append the visibility mask: M extra inputs) and
  // marker.align_on_all_visible (false: align on the visible alignment markers only). The
  // runtime's struct, carried unchanged into the checkpoints and the model file.
  runtime::MarkerNetOptions inputs;
  OcclusionOptions occlusion;
  int val_samples_per_frame = 1;      // seeded augmented copies of each val frame
  SequenceOptions sequence;           // kind = gru / tcn
  BlendCalibrationOptions blend;
};

// The joint predictor.
struct JointPredictorOptions : NetOptions {
  ShapeAugmentOptions shape;
};

struct TrainerOptions {
  double lr = 1e-3;                   // Adam learning rate
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_eps = 1e-7;             // Keras' default (the reference trained with Keras)
  double weight_decay = 0.0;
  int batch_size = 32;
  int max_epochs = 300;
  double lr_factor = 0.5;             // LR multiplied by this on a plateau
  int lr_patience = 5;                // epochs without val improvement before reducing
  double min_lr = 0.0;
  int early_stop_patience = 11;       // epochs without val improvement before stopping
  double min_delta = 0.0;             // val improvement smaller than this does not count
  // Training batches smaller than this run on one thread; `threads` is used for larger
  // ones and for evaluation. At batch 32 the matrices are too small to split: measured
  // here, 2 threads gave no gain on idle cores and were 10x slower on shared ones.
  int parallel_min_batch = 256;
};

// Fine-tuning (`train --init RUN`): the networks start from the best weights of a previous
// run instead of random ones. The run must have the same layout (marker names; joint names
// for the joint predictor) and the same network shapes (hidden widths, activation, mask
// inputs): train with the init run's config (--config RUN/config.toml) and change only
// what fine-tuning needs.
// Normalization policy: the init run's statistics are KEPT (this config's normalize,
// std_floor and shared_output_scale are not used). The weights were learned on inputs and
// outputs scaled by those statistics; statistics recomputed on the new data (often a few
// minutes of real takes) would change the function the network computes before the first
// step, and a frozen layer would see inputs it was never trained on.
struct FineTuneOptions {
  std::string init;       // run directory to start from; empty: random weights
  double lr = 0.0;        // initial learning rate when fine-tuning; 0: trainer.lr
  // The first N dense layers, counted from the input, keep their init weights (not
  // trained, not decayed). Must leave at least the output layer to train.
  int freeze_layers = 0;
};

struct OutputOptions {
  bool plot = true;                          // training-curve PNG via scripts/plot_training.py
  std::string python = "/usr/bin/python3";   // interpreter with matplotlib
  std::string plot_script;                   // empty: default_plot_script() (plot.h)
  bool progress = true;                      // live progress line
};

struct TrainOptions {
  uint64_t seed = 1;   // weights, shuffling, augmentation, dropout
  int threads = 2;     // torch intra-op threads (torch::set_num_threads)
  DataOptions data;
  MarkerPredictorOptions marker;
  JointPredictorOptions joint;
  TrainerOptions trainer;
  FineTuneOptions fine_tune;
  OutputOptions output;

  TrainOptions();      // reference sizes for marker / joint
  // Throws InputError(where, ...) naming the field, its value and the broken rule.
  void validate(const std::string& where) const;
};

// Every key of the table with its documentation, in file order.
struct OptionKey {
  std::string key;   // "trainer.lr"
  std::string doc;
};
std::vector<OptionKey> train_option_keys();

// Reads a config over the defaults; unknown keys, wrong types and invalid values throw
// InputError naming the file, line and key. Keys left out keep their default.
TrainOptions load_train_options(const std::string& path);
TrainOptions parse_train_options(const std::string& toml_text, const std::string& source);
// Sets one key from a TOML value ("3e-4", "[200, 200]", "\"truth\""; a bare word is taken
// as a string). Throws InputError(where, ...) for an unknown key or a bad value. Does not
// validate the whole struct (call validate() after the last change).
void set_train_option(TrainOptions* options, const std::string& key, const std::string& value,
                      const std::string& where);
// "key=value" form of --set.
void set_train_option_assignment(TrainOptions* options, const std::string& assignment,
                                 const std::string& where);
// What `train` runs with: `config` (empty: configs/train/reference.toml, or the built-in
// defaults with a warning when it is missing), then the "key=value" `overrides` in order,
// validated. InputError names the file or "command line".
TrainOptions resolve_train_options(const std::string& config,
                                   const std::vector<std::string>& overrides);
// The value of one key as TOML text (for tables of search results).
std::string get_train_option(const TrainOptions& options, const std::string& key);
// The complete resolved config as TOML, every key with its doc comment; parsing it gives
// back the same options.
std::string to_toml(const TrainOptions& options);

}  // namespace fingertrack::learn
