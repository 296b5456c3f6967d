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
// size (tails of 1-8, 9-16, 17-24 and 25-31 rows); a copy packed from another shape is ignored,
// even one of the same size.
TEST(DenseKernel, PackedLayoutIsBitIdentical) {
  // 128-416 rows: the AVX-512 kernel's groups of 4, 3, 2 and 1 blocks, with and without tails.
  std::printf("AVX-512 packed kernel: %s\n", dense_avx512_available() ? "yes" : "no");
  const std::pair<int, int> shapes[] = {{384, 45}, {200, 173}, {27, 200}, {26, 200}, {1, 1},
                                        {7, 3},    {33, 5},    {40, 1},   {63, 7},   {24, 3},
                                        {16, 5},   {9, 3},     {45, 4},   {64, 2},   {128, 6},
                                        {150, 200}, {224, 9},  {256, 3},  {416, 5},  {96, 31}};
  for (const auto& [rows, cols] : shapes) {
    const Eigen::MatrixXf W = Eigen::MatrixXf::Random(rows, cols);
    const Eigen::VectorXf x = Eigen::VectorXf::Random(cols), b = Eigen::VectorXf::Random(rows);
    const PackedMatrix P = pack_dense(W);
    if (!dense_avx2_available()) {
      EXPECT_TRUE(P.data.empty());
      continue;
    }
    ASSERT_EQ(P.data.size(), packed_dense_size(rows, cols));
    Eigen::VectorXf ref(rows), y = Eigen::VectorXf::Constant(rows, 1e30f);
    dense_forward(W.data(), rows, cols, x.data(), b.data(), ref.data(), DenseKernel::kAvx2);
    dense_forward(W, P, x.data(), b.data(), y.data());
    EXPECT_EQ(y, ref) << rows << "x" << cols;
    y.setConstant(1e30f);
    dense_forward(W, P, x.data(), b.data(), y.data(), DenseKernel::kAvx2);  // no AVX-512
    EXPECT_EQ(y, ref) << rows << "x" << cols << " AVX2 only";
  }
  // 30 x 10 and 32 x 10 both pack to 320 floats.
  const Eigen::MatrixXf W = Eigen::MatrixXf::Random(30, 10);
  const Eigen::MatrixXf other = Eigen::MatrixXf::Random(32, 10);
  const Eigen::VectorXf x = Eigen::VectorXf::Random(10), b = Eigen::VectorXf::Random(30);
  ASSERT_EQ(packed_dense_size(30, 10), packed_dense_size(32, 10));
  Eigen::VectorXf ref(30), y(30);
  dense_forward(W.data(), 30, 10, x.data(), b.data(), ref.data());
  dense_forward(W, pack_dense(other), x.data(), b.data(), y.data());
  EXPECT_EQ(y, ref);
}

// Every packed copy a bundle of this kind holds (the joint net's and the marker net's).
std::vector<PackedMatrix*> packed_copies(ModelBundle* b) {
  std::vector<PackedMatrix*> out;
  auto mlp = [&](Mlp& net) {
    for (DenseLayer& l : net.layers) out.push_back(&l.W_packed);
  };
  mlp(b->joint_net);
  if (Mlp* m = std::get_if<Mlp>(&b->marker_net)) mlp(*m);
  if (GruNet* g = std::get_if<GruNet>(&b->marker_net)) {
    for (GruLayer& l : g->layers) out.insert(out.end(), {&l.W_ih_packed, &l.W_hh_packed});
    mlp(g->head);
  }
  if (TcnNet* t = std::get_if<TcnNet>(&b->marker_net)) {
    for (TcnLayer& l : t->layers) out.push_back(&l.W_packed);
    mlp(t->head);
  }
  return out;
}

// pack_weights fills every layer of every kind and of the joint net, the steps use the copies,
// and no output changes.
TEST(DenseKernel, PackWeightsPacksEveryLayerAndChangesNoStep) {
  const ModelBundle mlp = testing::random_bundle(3, true);
  const ModelBundle bundles[] = {mlp, testing::with_random_gru(mlp, {40}, 4, 0.01f, {30, 20}, true),
                                 testing::random_tcn_bundle(5)};
  for (const ModelBundle& b : bundles) {
    const std::string kind = to_string(b.marker_kind());
    ModelBundle packed = b;
    pack_weights(&packed);
    const std::vector<PackedMatrix*> copies = packed_copies(&packed);
    ASSERT_GE(copies.size(), 3u) << kind;
    for (const PackedMatrix* P : copies) EXPECT_EQ(!P->data.empty(), dense_avx2_available()) << kind;
    std::vector<float> x(size_t(b.marker_net_inputs())), s0(size_t(b.marker_state_size()), 0.0f),
        s1 = s0, y0(size_t(3 * b.num_markers())), y1 = y0;
    std::vector<float> scratch(size_t(marker_net_scratch_size(b)));
    for (size_t i = 0; i < x.size(); ++i) x[i] = 0.01f * float(i % 7) - 0.02f;
    for (int t = 0; t < 3; ++t) {  // stateful kinds: the state too
      marker_net_step(b, x.data(), s0.data(), y0.data(), s0.data(), scratch.data());
      marker_net_step(packed, x.data(), s1.data(), y1.data(), s1.data(), scratch.data());
      EXPECT_EQ(y0, y1) << kind << " frame " << t;
      EXPECT_EQ(s0, s1) << kind << " frame " << t;
    }
    const Eigen::VectorXf markers = Eigen::Map<Eigen::VectorXf>(y0.data(), Eigen::Index(y0.size()));
    EXPECT_EQ(mlp_forward(b.joint_net, b.joint_norm, markers),
              mlp_forward(packed.joint_net, packed.joint_norm, markers));
    if (!dense_avx2_available()) continue;
    // The copies are what runs: the marker net's last packed layer zeroed moves the output.
    std::fill(copies.back()->data.begin(), copies.back()->data.end(), 0.0f);
    std::vector<float> s2(size_t(b.marker_state_size()), 0.0f), y2(y0.size());
    marker_net_step(packed, x.data(), s2.data(), y2.data(), s2.data(), scratch.data());
    std::vector<float> s3(size_t(b.marker_state_size()), 0.0f), y3(y0.size());
    marker_net_step(b, x.data(), s3.data(), y3.data(), s3.data(), scratch.data());
    EXPECT_NE(y2, y3) << kind;
  }
}

}  // namespace
}  // namespace fingertrack::detail
