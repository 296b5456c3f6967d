#pragma once
// The two networks as data: which model, its layer sizes, activation and dropout, from the
// training options and the dataset layout. Torch-free (the torch module is torch_net.h).
#include <string>
#include <vector>

#include "fingertrack/learn/train_options.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack {

enum class ModelKind { kMarker, kJoint };
const char* to_string(ModelKind kind);  // "marker" / "joint"
// "marker" / "joint"; throws InputError(where, ...) otherwise.
ModelKind parse_model_kind(const std::string& text, const std::string& where);

// tcn: the kernel size of every conv layer (layer i has dilation 2^i).
constexpr int kTcnKernel = 2;

struct NetSpec {
  NetKind kind = NetKind::kMlp;
  int inputs = 0;
  std::vector<int> hidden;            // mlp: dense widths; gru: GRU hidden sizes; tcn: channels
  std::vector<int> head;              // gru / tcn: dense widths after the recurrent layers
  bool head_sees_inputs = false;      // gru: the head's input is [last state ; inputs]
  int outputs = 0;
  Activation activation = Activation::kRelu;  // hidden layers; the output layer is linear
  std::vector<double> dropout;                // per hidden layer
  std::string describe() const;               // "27-200-150-200-27", "gru 45-128-27"
  // Weights and biases; each kind counts its own (learn/src/net_<kind>.cpp, via the registry).
  int64_t num_parameters() const;
};

// Weights and biases of dense layers inputs -> widths... -> outputs (an mlp, a kind's head).
int64_t dense_parameters(int inputs, const std::vector<int>& widths, int outputs);

// Marker predictor: 3M (+M mask) (+M time since seen) -> 3M. Joint predictor: 3M -> J.
NetSpec make_net_spec(ModelKind kind, const TrainOptions& options, int num_markers,
                      int num_joints);
const NetOptions& net_options(ModelKind kind, const TrainOptions& options);
// The marker inputs a model is trained with: the config's, with the mask and the time since
// seen always on for a recurrent kind.
MarkerNetOptions effective_marker_inputs(const TrainOptions& options);

}  // namespace fingertrack
