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

struct NetSpec {
  int inputs = 0;
  std::vector<int> hidden;
  int outputs = 0;
  Activation activation = Activation::kRelu;  // hidden layers; the output layer is linear
  std::vector<double> dropout;                // per hidden layer
  std::string describe() const;               // "27-200-150-200-27"
  int64_t num_parameters() const;
};

// Marker predictor: 3M (+M with marker.mask_inputs) -> 3M. Joint predictor: 3M -> J.
NetSpec make_net_spec(ModelKind kind, const TrainOptions& options, int num_markers,
                      int num_joints);
const NetOptions& net_options(ModelKind kind, const TrainOptions& options);

}  // namespace fingertrack
