#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdio>
#include <utility>

#include "../../libs/runtime/src/dense_kernel.h"
#include "runtime_test_util.h"

namespace fingertrack::detail {
namespace {

// Every block size of the AVX2 kernel (blocks of 32 rows and the masked tail of 1-31) against
// Eigen's product.
TEST(DenseKernel, AllKernelsMatchEigen) {
  std::printf("AVX2 kernel available: %s\n", dense_avx2_available() ? "yes" : "no");
  const std::pair<int, int> shapes[] = {{200, 27}, {150, 200}, {27, 200}, {26, 200},
                                        {1, 1},    {7, 3},     {33, 5},   {40, 1},
                                        {39, 4},   {15, 9},    {63, 7},   {24, 3}};
  for (const auto& [rows, cols] : shapes) {
    const Eigen::MatrixXf W = Eigen::MatrixXf::Random(rows, cols);
    const Eigen::VectorXf x = Eigen::VectorXf::Random(cols), b = Eigen::VectorXf::Random(rows);
    const Eigen::VectorXf ref = W * x + b;
    for (DenseKernel k : {DenseKernel::kAuto, DenseKernel::kPortable, DenseKernel::kAvx2}) {
      Eigen::VectorXf y = Eigen::VectorXf::Constant(rows, 1e30f);
      dense_forward(W.data(), rows, cols, x.data(), b.data(), y.data(), k);
      EXPECT_LT((y - ref).cwiseAbs().maxCoeff(), 1e-4f * (1.0f + float(cols)))
          << rows << "x" << cols << " kernel " << int(k);
    }
  }
}

// The packed layout gives the column-major AVX2 kernel's result bit for bit, on every block
// size; a packed copy of another shape is ignored.
TEST(DenseKernel, PackedLayoutIsBitIdentical) {
  const std::pair<int, int> shapes[] = {{384, 45}, {200, 173}, {27, 200}, {26, 200}, {1, 1},
                                        {7, 3},    {33, 5},    {40, 1},   {63, 7},   {24, 3}};
  for (const auto& [rows, cols] : shapes) {
    const Eigen::MatrixXf W = Eigen::MatrixXf::Random(rows, cols);
    const Eigen::VectorXf x = Eigen::VectorXf::Random(cols), b = Eigen::VectorXf::Random(rows);
    const std::vector<float> P = pack_dense(W.data(), rows, cols);
    if (!dense_avx2_available()) {
      EXPECT_TRUE(P.empty());
      continue;
    }
    ASSERT_EQ(P.size(), packed_dense_size(rows, cols));
    Eigen::VectorXf ref(rows), y = Eigen::VectorXf::Constant(rows, 1e30f);
    dense_forward(W.data(), rows, cols, x.data(), b.data(), ref.data(), DenseKernel::kAvx2);
    dense_forward(W, P, x.data(), b.data(), y.data());
    EXPECT_EQ(y, ref) << rows << "x" << cols;
  }
  const Eigen::MatrixXf W = Eigen::MatrixXf::Random(27, 20);
  const Eigen::MatrixXf other = Eigen::MatrixXf::Random(20, 20);
  const Eigen::VectorXf x = Eigen::VectorXf::Random(20), b = Eigen::VectorXf::Random(27);
  Eigen::VectorXf ref(27), y(27);
  dense_forward(W.data(), 27, 20, x.data(), b.data(), ref.data());
  dense_forward(W, pack_dense(other.data(), 20, 20), x.data(), b.data(), y.data());
  EXPECT_EQ(y, ref);
}

// pack_weights fills every kind's layers and the joint net, and changes no output.
TEST(DenseKernel, PackWeightsChangesNoStep) {
  const ModelBundle mlp = testing::random_bundle(3, true);
  const ModelBundle bundles[] = {
      mlp, testing::with_random_gru(mlp, {40}, 4, 0.01f, {30, 20}, true),
      testing::random_tcn_bundle(5)};
  for (const ModelBundle& b : bundles) {
    ModelBundle packed = b;
    pack_weights(&packed);
    EXPECT_EQ(!packed.joint_net.layers.front().W_packed.empty(), dense_avx2_available());
    std::vector<float> x(size_t(b.marker_net_inputs())), s0(size_t(b.marker_state_size()), 0.0f),
        s1 = s0, y0(size_t(3 * b.num_markers())), y1 = y0;
    std::vector<float> scratch(size_t(marker_net_scratch_size(b)));
    for (size_t i = 0; i < x.size(); ++i) x[i] = 0.01f * float(i % 7) - 0.02f;
    for (int t = 0; t < 3; ++t) {  // stateful kinds: the state too
      marker_net_step(b, x.data(), s0.data(), y0.data(), s0.data(), scratch.data());
      marker_net_step(packed, x.data(), s1.data(), y1.data(), s1.data(), scratch.data());
      EXPECT_EQ(y0, y1) << to_string(b.marker_kind) << " frame " << t;
      EXPECT_EQ(s0, s1) << to_string(b.marker_kind) << " frame " << t;
    }
    const Eigen::VectorXf markers = Eigen::Map<Eigen::VectorXf>(y0.data(), Eigen::Index(y0.size()));
    EXPECT_EQ(mlp_forward(b.joint_net, b.joint_norm, markers),
              mlp_forward(packed.joint_net, packed.joint_norm, markers));
  }
}

}  // namespace
}  // namespace fingertrack::detail
