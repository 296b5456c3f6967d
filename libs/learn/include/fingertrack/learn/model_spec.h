#pragma once
// The two networks as data: which model, its layer sizes, activation and dropout, from the
// training options and the dataset layout. Torch-free (the torch module is torch_net.h).
#include <string>
#include <variant>
#include <vector>

#include "fingertrack/learn/train_options.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::learn {

enum class ModelRole { kMarker, kJoint };
const char* to_string(ModelRole kind);  // "marker" / "joint"
// "marker" / "joint"; throws InputError(where, ...) otherwise.
ModelRole parse_model_role(const std::string& text, const std::string& where);

// tcn: the kernel size of every conv layer (layer i has dilation 2^i).
constexpr int kTcnKernel = 2;

// Each kind's own hyperparameters (beside NetSpec's shared ones), one struct per NetKind: the
// alternatives of KindSpec, in NetKind's order. The kind's learn/src/net_<kind>.cpp fills its
// struct from the options and writes it to / reads it from checkpoints.
struct MlpSpec {};                    // hidden: the dense widths
struct GruSpec {                      // hidden: the GRU layers' hidden sizes
  std::vector<int> head;              // dense widths after the last GRU layer
  bool head_sees_inputs = false;      // the head's input is [last state ; inputs]
};
struct TcnSpec {                      // hidden: the conv layers' channels
  std::vector<int> head;              // dense widths after the last conv layer
};
using KindSpec = std::variant<MlpSpec, GruSpec, TcnSpec>;

struct NetSpec {
  KindSpec arch;                      // the kind and its own hyperparameters
  int inputs = 0;
  std::vector<int> hidden;            // mlp: dense widths; gru: GRU hidden sizes; tcn: channels
  int outputs = 0;
  runtime::Activation activation = runtime::Activation::kRelu;  // hidden layers; the output layer is linear
  std::vector<double> dropout;                // per hidden layer
  runtime::NetKind kind() const { return runtime::NetKind(arch.index()); }
  // "27-200-150-200-27", "gru 45-128-27"; each kind writes its own (via the registry).
  std::string describe() const;
  // Weights and biases; each kind counts its own (learn/src/net_<kind>.cpp, via the registry).
  int64_t num_parameters() const;
};
// "45-128+in-200-27" (the kind's name in front unless it is an mlp): what describe() gives
// for layers inputs -> hidden (then "+in" when `plus_inputs`) -> head -> outputs.
std::string describe_layers(const NetSpec& spec, const std::vector<int>& head, bool plus_inputs);

// Weights and biases of dense layers inputs -> widths... -> outputs (an mlp, a kind's head).
int64_t dense_parameters(int inputs, const std::vector<int>& widths, int outputs);

// Marker predictor: 3M (+M mask) (+M time since seen) -> 3M. Joint predictor: 3M -> J.
NetSpec make_net_spec(ModelRole kind, const TrainOptions& options, int num_markers,
                      int num_joints);
const NetOptions& net_options(ModelRole kind, const TrainOptions& options);
// The marker inputs a model is trained with: the config's, with the mask and the time since
// seen always on for a recurrent kind.
runtime::MarkerNetOptions effective_marker_inputs(const TrainOptions& options);

}  // namespace fingertrack::learn
