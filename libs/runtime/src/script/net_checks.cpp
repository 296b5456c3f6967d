// The TorchScript check of the marker net, one per contract (here rather than in
// runtime/src/net_<kind>.cpp, which stay torch-free): the file's methods of the kind's contract
// run through the interpreter on small inputs and are compared with the kind's Eigen step
// (marker_net_step), so a new kind of an existing contract adds nothing here. predict_joints is
// checked for every kind.
#include <algorithm>
#include <cmath>
#include <vector>

#include "../net_kind.h"
#include "script_util.h"

namespace fingertrack::runtime::detail {
namespace {

void check_stateless_script(torch::jit::Module& m, const ModelBundle& b, const std::string& where) {
  torch::NoGradGuard no_grad;
  const int n_in = b.marker_net_inputs(), M3 = 3 * b.num_markers();
  Eigen::VectorXf x(n_in), expect(M3);
  for (int i = 0; i < n_in; ++i) x[i] = 0.05f * std::sin(0.7f * float(i) + 0.3f);
  std::vector<float> scratch(marker_net_scratch_size(b));
  marker_net_step(b, x.data(), nullptr, expect.data(), nullptr, scratch.data());
  torch::Tensor y;
  try {
    y = m.get_method("predict_markers")({torch_tensor(Eigen::MatrixXf(x.transpose()))}).toTensor();
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw core::InputError(where, "method predict_markers fails: " + what.substr(0, what.find('\n')));
  }
  expect_close(y, expect, "predict_markers", where);
}

// Steps the kind's check_frames() so every part of the state is read back at least once.
void check_step_script(torch::jit::Module& m, const ModelBundle& b, const std::string& where) {
  torch::NoGradGuard no_grad;
  const int n_in = b.marker_net_inputs(), S = b.marker_state_size(), M3 = 3 * b.num_markers();
  const int T = marker_net_ops(b.marker_kind()).check_frames(b);
  Eigen::MatrixXf x(n_in, T), y(M3, T);
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < n_in; ++i)
      x(i, t) = 0.05f * std::sin(0.7f * float(i) + 0.3f + 0.9f * float(t));
  Eigen::VectorXf s = Eigen::VectorXf::Zero(S);
  std::vector<float> scratch(marker_net_scratch_size(b));
  for (int t = 0; t < T; ++t)
    marker_net_step(b, x.col(t).data(), s.data(), y.col(t).data(), s.data(), scratch.data());
  auto fail = [&](const std::string& method, const std::exception& e) {
    std::string what = e.what();
    return core::InputError(where, "method " + method + " fails: " + what.substr(0, what.find('\n')));
  };
  auto frame = [&](int t) { return torch_tensor(Eigen::MatrixXf(x.col(t).transpose())); };
  torch::Tensor st;
  try {
    st = m.get_method("initial_state")({int64_t(1)}).toTensor();
  } catch (const std::exception& e) {
    throw fail("initial_state", e);
  }
  FT_CHECK_INPUT(st.dim() == 2 && st.size(0) == 1 && st.size(1) == S &&
                     (S == 0 || st.abs().max().item<float>() == 0.0f),
                 where, "initial_state(1) is not zeros [1, ", S, "] (the metadata's state size)");
  try {
    std::vector<torch::Tensor> frames;
    for (int t = 0; t < T; ++t) {
      frames.push_back(frame(t));
      auto r = m.get_method("step")({frames.back(), st}).toTuple();
      expect_close(r->elements()[0].toTensor(), y.col(t), "step (frame " + std::to_string(t) + ")",
                   where);
      st = r->elements()[1].toTensor();
    }
    expect_close(st, s, "step's state", where);
    const torch::Tensor seq = m.get_method("predict_sequence")({torch::stack(frames, 1)}).toTensor();
    FT_CHECK_INPUT(seq.dim() == 3 && seq.size(1) == T, where,
                   "predict_sequence does not return [B, T, 3M]");
    expect_close(seq.select(1, T - 1), y.col(T - 1), "predict_sequence", where);
  } catch (const core::InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw fail("step / predict_sequence", e);
  }
  bool refused = false;
  try {
    m.get_method("step")({frame(0), torch::zeros({1, S + 1})});
  } catch (const std::exception&) {
    refused = true;
  }
  FT_CHECK_INPUT(refused, where, "method step accepts a state of ", S + 1,
                 " floats (the metadata says ", S, ")");
}

}  // namespace

// The generated TorchScript and the Eigen pass must agree; a file whose code does not match
// its metadata (hand-edited, other tool) is refused instead of tracking differently.
void check_methods_agree(torch::jit::Module& m, const ModelBundle& b, const std::string& where) {
  if (marker_net_ops(b.marker_kind()).contract() == NetContract::kStep)
    check_step_script(m, b, where);
  else
    check_stateless_script(m, b, where);
  if (!b.has_joints()) return;
  torch::NoGradGuard no_grad;
  Eigen::VectorXf x(3 * b.num_markers());
  for (int i = 0; i < x.size(); ++i) x[i] = 0.05f * std::sin(0.7f * float(i) + 0.3f);
  torch::Tensor y;
  try {
    y = m.get_method("predict_joints")({torch_tensor(Eigen::MatrixXf(x.transpose()))}).toTensor();
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw core::InputError(where, "method predict_joints fails: " + what.substr(0, what.find('\n')));
  }
  expect_close(y, mlp_forward(b.joint_net, b.joint_norm, x), "predict_joints", where);
}

}  // namespace fingertrack::runtime::detail
