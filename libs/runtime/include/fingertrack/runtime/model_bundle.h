#pragma once
// A trained (or converted) model: the two networks of the reference pipeline plus everything
// the runtime needs to use them (marker order, template, alignment markers, joint order,
// normalization, the hand model used for post-processing and BVH) and where it came from.
//
// On disk it is ONE TorchScript file (torch::jit::Module saved with extra files):
//   methods  predict_markers(x [B, 3M] (+ [B, M] mask if marker_input_mask) object-space
//            metres, occluded = 0)            -> [B, 3M] object-space metres
//            predict_joints(x [B, 3M] markers aligned on the alignment markers)
//                                             -> [B, J] radians
//            forward(x, ...)                  -> predict_joints(predict_markers(x)) (no
//            re-alignment between the two: that is the runtime's job)
//   A marker-only model (trained with `train --model marker`) has no joint net: no
//   predict_joints, forward = predict_markers, metadata "joint_net": null, no joint names.
//   attributes fingertrack_format_version, hand, marker_names, joint_names, ...
//   extra files "metadata.json" (all metadata), "hand_model.toml", "train_config.toml".
// Normalization is applied inside the TorchScript methods; the Eigen runtime applies the same
// vectors (mlp_forward below), so both give the same numbers.
//
// This header is torch-free on purpose: learn, eval and the runtime include it widely.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace fingertrack {

constexpr int kModelFormatVersion = 1;

enum class Activation { kRelu, kLinear };
const char* to_string(Activation a);  // "relu" / "linear"
// "relu" / "linear"; throws InputError(where, ...) naming the expected values otherwise.
Activation parse_activation(const std::string& text, const std::string& where);

struct DenseLayer {
  Eigen::MatrixXf W;  // out x in
  Eigen::VectorXf b;  // out
  Activation activation = Activation::kRelu;
};

struct Mlp {
  std::vector<DenseLayer> layers;
  int inputs() const { return layers.empty() ? 0 : int(layers.front().W.cols()); }
  int outputs() const { return layers.empty() ? 0 : int(layers.back().W.rows()); }
  // Widest layer output (the scratch size mlp_forward needs).
  int max_width() const;
  // "27-200-150-200-27".
  std::string describe() const;
};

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
};

struct ModelBundle {
  int format_version = kModelFormatVersion;
  std::string hand = "left";                 // "left" / "right"
  std::vector<std::string> marker_names;     // M, order of the network inputs
  std::vector<int> alignment_markers;        // indices into marker_names (>= 3)
  Eigen::Matrix3Xf template_H;               // 3 x M object-space template, metres
  std::vector<std::string> joint_names;      // J, order of the joint outputs ("index1.x")
  MarkerNetOptions marker_options;
  Mlp marker_net;                            // 3M (or 4M) -> 3M
  Mlp joint_net;                             // 3M -> J, radians; empty: marker-only model
  Normalization marker_norm, joint_norm;
  // Provenance.
  std::string train_config;                  // training config text (TOML)
  std::string dataset;                       // dataset name / manifest text
  std::string hand_model;                    // hand model config text (TOML; BVH, post-processing)
  std::string created_by;                    // "fingertrack 0.1.0 export --run ..."
  std::string length_unit = "m";
  std::string angle_unit = "rad";

  int num_markers() const { return int(marker_names.size()); }
  int num_joints() const { return int(joint_names.size()); }
  // False for a marker-only model: it fills markers and predicts no angles (then
  // joint_names is empty and joint_norm identity).
  bool has_joints() const { return !joint_net.layers.empty(); }
  int marker_net_inputs() const {
    return marker_options.marker_input_mask ? 4 * num_markers() : 3 * num_markers();
  }
  // Names, shapes, indices, units and finiteness against each other; throws
  // InputError(where, ...) naming the first broken field.
  void validate(const std::string& where) const;
};

// TorchScript I/O (implemented with torch/script.h; this header stays torch-free).
// save: validates, then writes atomically. load: throws InputError(path, ...) when the file
// is not a TorchScript archive, not a fingertrack export, of an unknown format version, or
// when its shapes / names are inconsistent.
void save_model_file(const std::string& path, const ModelBundle& bundle);
ModelBundle load_model_file(const std::string& path);

// Plain Eigen forward pass of one sample with the bundle's normalization, no heap allocation:
// `in` has net.inputs() values, `out` net.outputs(); scratch_a / scratch_b hold at least
// net.max_width() floats each. norm may be identity.
void mlp_forward(const Mlp& net, const Normalization& norm, const float* in, float* out,
                 float* scratch_a, float* scratch_b);
// Convenience (allocates): one sample.
Eigen::VectorXf mlp_forward(const Mlp& net, const Normalization& norm, const Eigen::VectorXf& in);

}  // namespace fingertrack
