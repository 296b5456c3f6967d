#pragma once
// The seam between the runtime and the marker network's architecture (NetKind). Each kind is
// one file, runtime/src/net_<kind>.cpp, implementing MarkerNetOps: its Eigen step, its
// validation, its model-file parameters and metadata, and its TorchScript methods; the
// registry (net_registry.cpp) has one row per kind. Everything else (ModelBundle::validate,
// the model file, the tracker) goes through this interface. Private to the runtime.
//
// Torch-free: the model-file hooks write and read a TensorSet (model_file_util.h), which the
// runtime's reader fills from weights.bin and the TorchScript writer registers as the module's
// parameters. The check of a kind's TorchScript methods against its step() runs the
// interpreter, so it lives with the writer (script/net_checks.cpp, one function per contract).
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::runtime::detail {

class TensorSet;

enum class NetContract {
  kStateless,  // "stateless": predict_markers(x [B, in]) -> [B, 3M]
  kStep,       // "step": step(x, state) -> (y, state), initial_state, predict_sequence
};
const char* to_string(NetContract c);

// The TorchScript methods every stateful kind shares on top of its own step(x, state):
// initial_state(batch), predict_sequence(x [B, T, in]) from the zero state, and forward
// (the joint predictor on every frame of the sequence, or the markers of a marker-only model).
std::string stateful_methods_script(const ModelBundle& b, const std::string& kind, int state_size);

// A network's normalization (ModelBundle: empty vectors = identity), in place: every kind's
// step normalizes its input copy and denormalizes its output with these.
inline void normalize_input(const Normalization& n, Eigen::Map<Eigen::VectorXf> x) {
  if (n.input_mean.size()) x -= n.input_mean;
  if (n.input_std.size()) x.array() /= n.input_std.array();
}
inline void denormalize_output(const Normalization& n, Eigen::Map<Eigen::VectorXf> y) {
  if (n.output_std.size()) y.array() *= n.output_std.array();
  if (n.output_mean.size()) y += n.output_mean;
}

class MarkerNetOps {
 public:
  virtual ~MarkerNetOps() = default;
  virtual NetKind kind() const = 0;
  virtual const char* name() const = 0;  // to_string(NetKind): metadata "marker_kind"
  virtual NetContract contract() const = 0;

  // Eigen (no allocation in step). state_size 0: stateless, step ignores the state pointers.
  virtual int state_size(const ModelBundle& b) const = 0;
  virtual int scratch_size(const ModelBundle& b) const = 0;
  virtual void step(const ModelBundle& b, const float* in, const float* state_in, float* out,
                    float* state_out, float* scratch) const = 0;
  virtual std::string describe(const ModelBundle& b) const = 0;
  // Frames the TorchScript check (script/net_checks.cpp) steps a stateful kind through: enough
  // that every part of the state is read back at least once.
  virtual int check_frames(const ModelBundle&) const { return 2; }
  // Fills the packed copies of this kind's layers in b (pack_weights).
  virtual void pack(ModelBundle* b) const = 0;
  // Shapes and finiteness of this kind's net in b: `inputs` -> `outputs`.
  virtual void validate(const ModelBundle& b, int inputs, int outputs,
                        const std::string& where) const = 0;

  // Model file: metadata.json "marker_net", the parameters (names "marker_*"; the marker
  // normalization buffers marker_in_mean / _in_std / _out_mean / _out_std are registered by
  // the caller for every kind), and the TorchScript source of the marker methods of the
  // contract plus `forward`.
  virtual nlohmann::json metadata(const ModelBundle& b) const = 0;
  virtual void save_parameters(TensorSet& m, const ModelBundle& b) const = 0;
  virtual std::string script(const ModelBundle& b) const = 0;
  // Reads this kind's net from the file's tensors (meta: metadata.json "marker_net") into b.
  virtual void load(const TensorSet& m, const nlohmann::json& meta, ModelBundle* b,
                    const std::string& where) const = 0;
};

// The registry (net_registry.cpp).
const MarkerNetOps& marker_net_ops(NetKind k);
const MarkerNetOps* find_marker_net_ops(const std::string& name);  // nullptr: unknown
std::string known_marker_net_kinds();  // "\"mlp\", \"gru\""
// Every registered kind, in registry order (nullptr-terminated).
const MarkerNetOps* const* all_marker_net_ops();

// Shared by the kinds and the joint net: an MLP's packed copies (pack_weights;
// model_bundle.cpp).
void pack_mlp(Mlp* net);
// Shared by the kinds and the joint net: shapes / finiteness of an MLP (model_bundle.cpp).
void validate_mlp(const Mlp& net, const std::string& name, int inputs, int outputs,
                  const std::string& where);

}  // namespace fingertrack::runtime::detail
