#pragma once
// A trained (or converted) model: the two networks of the reference pipeline plus everything
// the runtime needs to use them (marker order, template, alignment markers, joint order,
// normalization, the hand model used for post-processing and BVH) and where it came from.
//
// On disk it is ONE TorchScript file (a zip archive: torch::jit::Module saved with extra files)
// that Python's torch.jit.load runs, and that the runtime reads without a TorchScript
// interpreter. The marker net's methods follow its kind's contract (metadata
// "marker_contract"); x is [3M object-space metres, occluded = 0 | M mask if
// marker_input_mask | M seconds if time_since_seen_inputs]:
//   "stateless" (mlp):
//            predict_markers(x [B, in])       -> [B, 3M] object-space metres
//            forward(x)                       -> predict_joints(predict_markers(x))
//   "step" (gru, tcn):
//            step(x [B, in], state [B, S])    -> (y [B, 3M], state [B, S]); a state of another
//                                                size raises
//            initial_state(batch: int)        -> zeros [B, S]
//            predict_sequence(x [B, T, in])   -> [B, T, 3M], from the initial state
//            forward(x [B, T, in])            -> predict_joints of every frame [B, T, J]
//   both:    predict_joints(x [B, 3M] markers aligned on the alignment markers)
//                                             -> [B, J] radians
//   (no re-alignment between the two nets in forward: that is the runtime's job)
//   A marker-only model (trained with `train --model marker`) has no joint net: no
//   predict_joints, forward = predict_markers (gru: predict_sequence), metadata "joint_net":
//   null, no joint names.
//   attributes fingertrack_format_version, hand, marker_names, joint_names, ...; version 2
//   also marker_kind, marker_state_size, time_since_seen_inputs, time_since_seen_cap_s.
//   extra files (stored, uncompressed entries "<archive>/extra/<name>"):
//     "metadata.json"  all metadata, with "weights": the index of weights.bin (each tensor's
//                      name, shape and byte offset; float32, little-endian, row-major)
//     "weights.bin"    every tensor of the module (weights, normalization, template) again,
//                      plain: what the runtime reads (load_model_file below)
//     "hand_model.toml", "train_config.toml", "dataset.txt".
//   Files written before weights.bin existed are refused by the runtime with a message saying
//   to re-export them; `fingertrack inspect OLD.pt --upgrade NEW.pt` converts one.
// Normalization is applied inside the TorchScript methods; the Eigen runtime applies the same
// vectors (mlp_forward below), so both give the same numbers.
//
// This header is torch-free on purpose: learn, eval and the runtime include it widely.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace fingertrack::runtime {

// Version 2 adds the marker network's kind (NetKind), its method contract and state size, and
// the time-since-seen inputs; version 1 files (MLP marker nets only) are still read, and
// written when ModelBundle::format_version is 1.
constexpr int kModelFormatVersion = 2;

enum class Activation { kRelu, kLinear };
const char* to_string(Activation a);  // "relu" / "linear"
// "relu" / "linear"; throws InputError(where, ...) naming the expected values otherwise.
Activation parse_activation(const std::string& text, const std::string& where);

// A weight matrix in the order the runtime's AVX2 kernel reads it, with the shape it was
// packed from (pack_weights); empty: not packed. The layers' `*_packed` members are a runtime
// cache beside their W: in float they change no result, and model files, checkpoints and the
// TorchScript never see them. `half` holds the same layout in IEEE half precision instead of
// `data` (pack_weights with WeightPrecision::kHalf): each weight rounded to the nearest half,
// converted back exactly and accumulated in float.
struct PackedMatrix {
  int rows = 0, cols = 0;
  std::vector<float> data;
  std::vector<uint16_t> half;
};

struct DenseLayer {
  Eigen::MatrixXf W;  // out x in
  Eigen::VectorXf b;  // out
  Activation activation = Activation::kRelu;
  PackedMatrix W_packed;
};

// The marker network's architecture: which alternative a MarkerNet holds (its index, in this
// order). A new kind: the value here and its weights in MarkerNet (below), one
// runtime/src/net_<kind>.cpp plus a registry row (runtime) and one learn/src/net_<kind>.cpp
// plus a registry row (learn): docs/contributing.md, "Adding a network kind".
enum class NetKind {
  kMlp,  // "mlp": stateless, x [B, in] -> y [B, out]
  kGru,  // "gru": causal recurrent, step(x [B, in], state [B, S]) -> (y [B, out], state)
  kTcn,  // "tcn": causal dilated temporal convolution, the same step contract as gru
};
const char* to_string(NetKind k);  // "mlp" / "gru" / "tcn"
// to_string of every NetKind, in the order of the values (config enums index it).
const std::vector<std::string>& net_kind_names();
// Throws InputError(where, ...) naming the text and the known kinds.
NetKind parse_net_kind(const std::string& text, const std::string& where);

struct Mlp {
  std::vector<DenseLayer> layers;
  int inputs() const { return layers.empty() ? 0 : int(layers.front().W.cols()); }
  int outputs() const { return layers.empty() ? 0 : int(layers.back().W.rows()); }
  // Widest layer output (the scratch size mlp_forward needs).
  int max_width() const;
  // "27-200-150-200-27".
  std::string describe() const;
};

// One GRU layer with PyTorch's equations and gate order (r, z, n), H = hidden size:
//   r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//   z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//   n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//   h' = (1 - z) * n + z * h
// The rows of W_ih / W_hh / b_ih / b_hh are [r; z; n] blocks of H (torch's weight_ih_l<k>...).
struct GruLayer {
  Eigen::MatrixXf W_ih;  // 3H x in
  Eigen::MatrixXf W_hh;  // 3H x H
  Eigen::VectorXf b_ih;  // 3H
  Eigen::VectorXf b_hh;  // 3H
  PackedMatrix W_ih_packed, W_hh_packed;
  int inputs() const { return int(W_ih.cols()); }
  int hidden() const { return int(W_hh.cols()); }
};

// A causal recurrent network: GRU layers in sequence, then a dense head on the last layer's
// hidden state (its last layer linear). The state is the hidden states of every layer,
// concatenated in layer order (state_size() floats; zeros = a fresh start).
struct GruNet {
  std::vector<GruLayer> layers;
  Mlp head;
  // The head's input is [last layer's state ; this frame's normalized inputs] (a per-frame
  // path beside the recurrent one) instead of the state alone.
  bool head_sees_inputs = false;
  int inputs() const { return layers.empty() ? 0 : layers.front().inputs(); }
  int outputs() const { return head.outputs(); }
  int state_size() const;
  // "gru(95: 128x2)-64-57"-style summary.
  std::string describe() const;
};

// One causal dilated convolution layer (torch's conv1d on the frames, left zero padding
// (kernel - 1) * dilation): y_t = act(b + sum_j W_j x_{t - (kernel - 1 - j) * dilation}).
// W is [W_0 | ... | W_{kernel-1}], the taps side by side, oldest first (torch's weight
// [out, in, kernel] with the tap axis moved before the channels); the last tap is the current
// frame.
struct TcnLayer {
  Eigen::MatrixXf W;  // out x (kernel * in)
  Eigen::VectorXf b;  // out
  int kernel = 2;
  int dilation = 1;
  Activation activation = Activation::kRelu;
  PackedMatrix W_packed;
  int inputs() const { return kernel > 0 ? int(W.cols()) / kernel : 0; }
  int outputs() const { return int(W.rows()); }
  // Past input frames the layer remembers.
  int history() const { return (kernel - 1) * dilation; }
};

// A causal temporal convolution network: conv layers in sequence, then a dense head on the
// last layer's output (its last layer linear). The state is each layer's last history()
// input frames, oldest first, the layers concatenated in order (state_size() floats; zeros =
// a fresh start, the same as the zero padding of training).
struct TcnNet {
  std::vector<TcnLayer> layers;
  Mlp head;
  int inputs() const { return layers.empty() ? 0 : layers.front().inputs(); }
  int outputs() const { return head.outputs(); }
  int state_size() const;
  // Frames an output depends on: 1 + the sum of the layers' history().
  int receptive_field() const;
  // "tcn(95: 64x3 k2 d1-2-4)-57"-style summary.
  std::string describe() const;
};

// The marker network: the weights of exactly one kind (a closed sum type, alternatives in
// NetKind's order). ModelBundle and learn's checkpoints hold and move it whole; only the
// kind's own files (runtime and learn net_<kind>.cpp) look inside an alternative.
using MarkerNet = std::variant<Mlp, GruNet, TcnNet>;
inline NetKind kind_of(const MarkerNet& net) { return NetKind(net.index()); }

// Affine maps around a network: x_net = (x - input_mean) / input_std and
// y = y_net * output_std + output_mean. An empty vector means identity (mean 0 / std 1).
struct Normalization {
  Eigen::VectorXf input_mean, input_std;
  Eigen::VectorXf output_mean, output_std;
  bool identity() const {
    return input_mean.size() == 0 && input_std.size() == 0 && output_mean.size() == 0 &&
           output_std.size() == 0;
  }
};

struct MarkerNetOptions {
  // The visibility mask (1 = observed) is appended as M extra inputs after the 3M
  // coordinates (network input size 4M). The reference model does not (3M inputs).
  bool marker_input_mask = false;
  // Markers are aligned to the template on all visible markers before the marker network
  // (reference behaviour); false: on the visible alignment markers only.
  bool align_on_all_visible = true;
  // Time since each marker was last seen, in seconds, appended as M more inputs after the
  // mask: 0 while visible, min(now - last seen, time_since_seen_cap_s) while hidden, the cap
  // when it has not been seen since the start (or a reset). Recurrent marker nets use it.
  bool time_since_seen_inputs = false;
  float time_since_seen_cap_s = 2.0f;
  // A hidden marker's coordinate inputs hold its object-space position from the last frame it
  // was seen (0 when not seen since the start or a reset) instead of 0: the net corrects a
  // hand-relative last known position rather than recalling it. Recurrent marker nets only.
  bool hold_hidden_inputs = false;
};

// The classical blend (metadata "classical_blend"; absent or alpha empty: off): each hidden
// marker the tracker fills is reported as
//   classical + alpha[m, cell] * (network estimate - classical)
// with `classical` the affine combination of the visible markers (AffineFiller,
// classical_estimate.h, on the world positions: evaluate's affine-combination baseline) and
// the network estimate the tracker's own (marker net plus temporal offsets). alpha is fitted
// on the validation split after training (learn/classical_blend.h): least squares per marker
// and cell, clamped to [0, 1], so on those samples no cell is worse than the classical
// estimate, and with alpha = 0 the tracker reports the baseline. A cell is a bin of the
// marker's time since seen (the number of edges_s below it), of how far the visible markers
// have deformed non-affinely since the affine weights were fitted (AffineFiller::
// deformation_m, deformation_edges_m) and of the distance between the two estimates
// (disagreement_edges_m): the affine combination is nearly exact for a marker dropped a frame
// ago or while the hand holds its shape, whatever the motion, and fails with heavy tails when
// the fingers move during a long occlusion, while the network's error stays bounded; where
// the two disagree by centimetres one of them is that far off. Where the affine combination has no estimate yet
// (a marker not known since the start), the network's estimate is kept.
struct ClassicalBlend {
  std::vector<float> edges_s = {0.025f, 0.1f, 0.3f, 1.0f};        // ascending, > 0
  std::vector<float> deformation_edges_m = {0.0005f, 0.002f, 0.005f};  // ascending, > 0
  std::vector<float> disagreement_edges_m = {0.003f, 0.01f, 0.03f};  // ascending, > 0
  Eigen::MatrixXf alpha;  // M x bins(), each in [0, 1]; empty: off (the network's estimate)
  bool enabled() const { return alpha.size() > 0; }
  int time_bins() const { return int(edges_s.size()) + 1; }
  int deformation_bins() const { return int(deformation_edges_m.size()) + 1; }
  int disagreement_bins() const { return int(disagreement_edges_m.size()) + 1; }
  int bins() const { return time_bins() * deformation_bins() * disagreement_bins(); }
  // Column of alpha: (time bin * deformation_bins() + deformation bin) * disagreement_bins()
  // + disagreement bin.
  int cell(float time_since_seen_s, float deformation_m, float disagreement_m) const {
    int t = 0, f = 0, d = 0;
    for (float e : edges_s) t += time_since_seen_s > e ? 1 : 0;
    for (float e : deformation_edges_m) f += deformation_m > e ? 1 : 0;
    for (float e : disagreement_edges_m) d += disagreement_m > e ? 1 : 0;
    return (t * deformation_bins() + f) * disagreement_bins() + d;
  }
  // "off" or "13 markers x 80 cells (time since seen 0.025, 0.1, 0.3, 1 s; deformation
  // 0.0005, 0.002, 0.005 m; disagreement 0.003, 0.01, 0.03 m), mean alpha 0.62 ...".
  std::string describe() const;
  // InputError(where, ...) naming the field and the rule; M markers.
  void validate(int num_markers, const std::string& where) const;
};

struct ModelBundle {
  int format_version = kModelFormatVersion;
  std::string hand = "left";                 // "left" / "right"
  std::vector<std::string> marker_names;     // M, order of the network inputs
  std::vector<int> alignment_markers;        // indices into marker_names (>= 3)
  Eigen::Matrix3Xf template_H;               // 3 x M object-space template, metres
  std::vector<std::string> joint_names;      // J, order of the joint outputs ("index1.x")
  MarkerNetOptions marker_options;
  MarkerNet marker_net;                      // 3M (+M mask) (+M time) -> 3M, of any kind
  Mlp joint_net;                             // 3M -> J, radians; empty: marker-only model
  Normalization marker_norm, joint_norm;
  ClassicalBlend classical_blend;            // hidden markers vs the affine combination
  // Provenance.
  std::string train_config;                  // training config text (TOML)
  std::string dataset;                       // dataset name / manifest text
  std::string hand_model;                    // hand model config text (TOML; BVH, post-processing)
  std::string created_by;                    // "fingertrack 0.1.0 export --run ..."
  std::string length_unit = "m";
  std::string angle_unit = "rad";

  NetKind marker_kind() const { return kind_of(marker_net); }
  int num_markers() const { return int(marker_names.size()); }
  int num_joints() const { return int(joint_names.size()); }
  // False for a marker-only model: it fills markers and predicts no angles (then
  // joint_names is empty and joint_norm identity).
  bool has_joints() const { return !joint_net.layers.empty(); }
  // [3M object-space coordinates | M mask if marker_input_mask | M seconds if
  // time_since_seen_inputs].
  int marker_net_inputs() const {
    return (3 + (marker_options.marker_input_mask ? 1 : 0) +
            (marker_options.time_since_seen_inputs ? 1 : 0)) *
           num_markers();
  }
  // Floats of the marker net's state (0 for a stateless kind).
  int marker_state_size() const;
  // "27-200-150-200-27", "gru(45: 128)-27".
  std::string describe_marker_net() const;
  // What the file holds, a line per item (format, hand, markers, networks, their kind and
  // contract, inputs, provenance), as `fingertrack inspect MODEL.pt` and `export` print it.
  std::string describe() const;
  // Names, shapes, indices, units and finiteness against each other (format version 1 or 2;
  // version 1 holds an MLP without time inputs); throws InputError(where, ...) naming the
  // first broken field.
  void validate(const std::string& where) const;
};

// Model files. load_model_file / load_model_bytes (the runtime, torch-free): read
// metadata.json, weights.bin and the extra text files with a bounds-checked zip reader;
// InputError(path / where, ...) when the data is not a zip archive, not a fingertrack export,
// of an unknown format version, written before weights.bin existed, damaged (CRC, sizes), or
// when its shapes / names are inconsistent. They do not run the TorchScript methods:
// check_model_file (script_model.h) compares those with the weights.
// save_model_file is implemented in fingertrack::runtime_script (links libtorch): validates,
// then writes atomically.
void save_model_file(const std::string& path, const ModelBundle& bundle);
ModelBundle load_model_file(const std::string& path);
// `data` (size bytes) is only read during the call; `where` names it in errors.
ModelBundle load_model_bytes(const void* data, size_t size, const std::string& where);

// Plain Eigen forward pass of one sample with the bundle's normalization, no heap allocation:
// `in` has net.inputs() values, `out` net.outputs(); scratch_a / scratch_b hold at least
// net.max_width() floats each. norm may be identity.
void mlp_forward(const Mlp& net, const Normalization& norm, const float* in, float* out,
                 float* scratch_a, float* scratch_b);
// Convenience (allocates): one sample.
Eigen::VectorXf mlp_forward(const Mlp& net, const Normalization& norm, const Eigen::VectorXf& in);

// One step of a GRU net for one sample with the bundle's normalization, no heap allocation:
// `in` net.inputs() values, `state_in` / `state_out` net.state_size() (may be the same
// buffer), `out` net.outputs(); `scratch` holds gru_scratch_size(net) floats.
int gru_scratch_size(const GruNet& net);
void gru_step(const GruNet& net, const Normalization& norm, const float* in, const float* state_in,
              float* out, float* state_out, float* scratch);

// The marker net of any kind, one sample, with marker_norm, no heap allocation: what the
// tracker runs. `in` marker_net_inputs() values, `out` 3M, `state_in` / `state_out`
// marker_state_size() floats (may be the same buffer; unused, may be null, for a stateless
// kind), `scratch` marker_net_scratch_size(b) floats.
int marker_net_scratch_size(const ModelBundle& b);
void marker_net_step(const ModelBundle& b, const float* in, const float* state_in, float* out,
                     float* state_out, float* scratch);

// Precision of the packed weights the per-frame forward passes multiply by (accumulation is
// float either way). kHalf: each weight of the marker net rounded to IEEE half (relative
// change <= 2^-11), half the memory traffic; the joint net stays float; needs F16C (else packed
// in float). Measured in docs/results/runtime-speed.md.
enum class WeightPrecision { kFloat, kHalf };
const char* to_string(WeightPrecision p);  // "float" / "half"
// "float" / "half"; throws InputError(where, ...) naming the expected values otherwise.
WeightPrecision parse_weight_precision(const std::string& text, const std::string& where);

// Fills every layer's packed copy (the joint net and the marker net of any kind) on a CPU
// with the AVX2 kernel; a no-op elsewhere. In float, results stay the same bit for bit; the
// per-frame forward passes run faster (bench_runtime). kHalf: the marker net's copies in half
// precision (the joint net's in float) where the CPU has F16C and every weight of the matrix fits in a half (|w| <= 65504), float
// otherwise; results move by the weights' rounding. Call it after the last change of the
// weights: a packed copy does not follow later edits of W (a copy packed from another shape is
// ignored; one of the same shape is used as it is). The Tracker packs its own copy of the
// bundle (TrackerOptions::weight_precision).
void pack_weights(ModelBundle* b, WeightPrecision precision = WeightPrecision::kFloat);

}  // namespace fingertrack::runtime
