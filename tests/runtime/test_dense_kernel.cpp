#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <utility>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include "../../libs/runtime/src/dense_kernel.h"
#include "fingertrack/core/error.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime::detail {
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
  // The AVX-512 kernel's chunks of 1-16 registers, the last one full or masked, one chunk or
  // several (257, 416, 513 rows); the same copies run without AVX-512 at the chunks' stride.
  std::printf("AVX-512 packed kernel: %s\n", dense_avx512_available() ? "yes" : "no");
  const std::pair<int, int> shapes[] = {{384, 45}, {200, 173}, {27, 200}, {26, 200}, {1, 1},
                                        {7, 3},    {33, 5},    {40, 1},   {63, 7},   {24, 3},
                                        {16, 5},   {9, 3},     {45, 4},   {64, 2},   {128, 6},
                                        {150, 200}, {224, 9},  {256, 3},  {416, 5},  {96, 31},
                                        {257, 3},  {241, 4},   {255, 2},  {513, 2},  {136, 5}};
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
// Calls f(W, packed copy of W) for every weight matrix of the bundle: the joint net's and the
// marker net's, whatever its kind.
template <typename F>
void for_each_weight(ModelBundle* b, F f) {
  auto mlp = [&](Mlp& net) {
    for (DenseLayer& l : net.layers) f(l.W, l.W_packed);
  };
  mlp(b->joint_net);
  if (Mlp* m = std::get_if<Mlp>(&b->marker_net)) mlp(*m);
  if (GruNet* g = std::get_if<GruNet>(&b->marker_net)) {
    for (GruLayer& l : g->layers) {
      f(l.W_ih, l.W_ih_packed);
      f(l.W_hh, l.W_hh_packed);
    }
    mlp(g->head);
  }
  if (TcnNet* t = std::get_if<TcnNet>(&b->marker_net)) {
    for (TcnLayer& l : t->layers) f(l.W, l.W_packed);
    mlp(t->head);
  }
}

std::vector<PackedMatrix*> packed_copies(ModelBundle* b) {
  std::vector<PackedMatrix*> out;
  for_each_weight(b, [&](Eigen::MatrixXf&, PackedMatrix& P) { out.push_back(&P); });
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

// Half precision: the software conversion, against known values, every half, and F16C.
uint16_t half_bits(float x) { return float_to_half(x); }

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("f16c"))) uint16_t hardware_half(float x) {
  return uint16_t(_cvtss_sh(x, _MM_FROUND_TO_NEAREST_INT));
}
#endif

TEST(HalfPrecision, ConversionRoundsToNearestEven) {
  EXPECT_EQ(half_bits(1.0f), 0x3c00);
  EXPECT_EQ(half_bits(-2.0f), 0xc000);
  EXPECT_EQ(half_bits(0.0f), 0x0000);
  EXPECT_EQ(half_bits(-0.0f), 0x8000);
  EXPECT_EQ(half_bits(65504.0f), 0x7bff);   // the largest half
  EXPECT_EQ(half_bits(65519.0f), 0x7bff);   // below the midpoint to 65536
  EXPECT_EQ(half_bits(65520.0f), 0x7c00);   // the midpoint rounds to even: infinity
  EXPECT_EQ(half_bits(1.0f + 0x1p-11f), 0x3c00);          // tie, to even (down)
  EXPECT_EQ(half_bits(1.0f + 3 * 0x1p-11f), 0x3c02);      // tie, to even (up)
  EXPECT_EQ(half_bits(1.0f + 0x1p-11f + 0x1p-20f), 0x3c01);  // above the tie
  EXPECT_EQ(half_bits(0x1p-14f), 0x0400);   // the smallest normal
  EXPECT_EQ(half_bits(0x1p-24f), 0x0001);   // the smallest subnormal
  EXPECT_EQ(half_bits(0x1p-25f), 0x0000);   // tie, to even (zero)
  EXPECT_EQ(half_bits(1.5f * 0x1p-24f), 0x0002);  // tie, to even (up)
  EXPECT_EQ(half_bits(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_TRUE(std::isnan(round_to_half(std::numeric_limits<float>::quiet_NaN())));
  // Every half converts to float and back to itself (NaNs stay NaN).
  for (uint32_t h = 0; h < 0x10000u; ++h) {
    const float f = half_to_float(uint16_t(h));
    if ((h & 0x7c00u) == 0x7c00u && (h & 0x3ffu) != 0) {
      EXPECT_TRUE(std::isnan(f)) << h;
      continue;
    }
    ASSERT_EQ(half_bits(f), h) << h;
  }
  // Random floats: within 2^-11 relative (normal range), and F16C's conversion where it runs.
  std::mt19937 rng(5);
  std::uniform_int_distribution<uint32_t> bits;
  for (int i = 0; i < 1000000; ++i) {
    const uint32_t u = bits(rng);
    float x;
    std::memcpy(&x, &u, sizeof x);
    if (std::isnan(x)) continue;
    const float r = round_to_half(x);
    if (std::fabs(x) >= 0x1p-14f && std::fabs(x) <= 65504.0f) {
      ASSERT_LE(std::fabs(r - x), 0x1p-11f * std::fabs(x)) << x;
    }
#if defined(__x86_64__) && defined(__GNUC__)
    if (dense_f16c_available()) {
      ASSERT_EQ(half_bits(x), hardware_half(x)) << x;
    }
#endif
  }
}

// The half kernels give the float kernels' result on the rounded weights, bit for bit, on
// every block size, with and without AVX-512; against the float weights within the rounding
// bound (below).
TEST(HalfPrecision, PackedHalfIsTheFloatKernelOnRoundedWeights) {
  std::printf("F16C: %s\n", dense_f16c_available() ? "yes" : "no");
  const std::pair<int, int> shapes[] = {{384, 45}, {200, 173}, {27, 200}, {26, 200}, {1, 1},
                                        {7, 3},    {33, 5},    {40, 1},   {63, 7},   {24, 3},
                                        {16, 5},   {9, 3},     {45, 4},   {64, 2},   {128, 6},
                                        {150, 200}, {224, 9},  {256, 3},  {416, 5},  {96, 31},
                                        {257, 3},  {241, 4},   {255, 2},  {513, 2},  {136, 5}};
  for (const auto& [rows, cols] : shapes) {
    const Eigen::MatrixXf W = Eigen::MatrixXf::Random(rows, cols);
    const Eigen::MatrixXf Wr = W.unaryExpr([](float w) { return round_to_half(w); });
    const Eigen::VectorXf x = Eigen::VectorXf::Random(cols), b = Eigen::VectorXf::Random(rows);
    const PackedMatrix P = pack_dense(W, WeightPrecision::kHalf);
    if (!dense_f16c_available()) {  // the float copy (or none without AVX2)
      EXPECT_TRUE(P.half.empty());
      EXPECT_EQ(P.data, pack_dense(W, WeightPrecision::kFloat).data);
      continue;
    }
    ASSERT_TRUE(P.data.empty());
    ASSERT_EQ(P.half.size(), packed_dense_size(rows, cols));
    Eigen::VectorXf ref(rows), y = Eigen::VectorXf::Constant(rows, 1e30f);
    dense_forward(Wr.data(), rows, cols, x.data(), b.data(), ref.data(), DenseKernel::kAvx2);
    dense_forward(W, P, x.data(), b.data(), y.data());
    EXPECT_EQ(y, ref) << rows << "x" << cols;
    y.setConstant(1e30f);
    dense_forward(W, P, x.data(), b.data(), y.data(), DenseKernel::kAvx2);  // no AVX-512
    EXPECT_EQ(y, ref) << rows << "x" << cols << " AVX2 only";
    // Each weight moves by at most 2^-11 |w| (|w| >= 2^-14 here, else by 2^-25, covered by
    // the second term), and each float sum of cols products carries at most cols * 2^-24 of
    // sum |w x| + |b| (the standard bound gamma_n; the two sums differ by both of theirs).
    Eigen::VectorXf exact(rows);
    dense_forward(W.data(), rows, cols, x.data(), b.data(), exact.data(), DenseKernel::kAvx2);
    const Eigen::VectorXf s = W.cwiseAbs() * x.cwiseAbs();
    const Eigen::ArrayXf bound = 0x1p-11f * s.array() +
                                 2.0f * float(cols + 1) * 0x1p-24f * (s + b.cwiseAbs()).array() +
                                 float(cols) * 0x1p-25f;
    EXPECT_TRUE(((y - exact).array().abs() <= bound).all()) << rows << "x" << cols;
  }
  if (!dense_f16c_available()) return;
  // A copy packed from another shape of the same size is ignored (the float column-major
  // kernel runs on W), in half too.
  const Eigen::MatrixXf W = Eigen::MatrixXf::Random(30, 10);
  const Eigen::VectorXf x = Eigen::VectorXf::Random(10), b = Eigen::VectorXf::Random(30);
  Eigen::VectorXf ref(30), y(30);
  dense_forward(W.data(), 30, 10, x.data(), b.data(), ref.data());
  dense_forward(W, pack_dense(Eigen::MatrixXf::Random(32, 10), WeightPrecision::kHalf), x.data(),
                b.data(), y.data());
  EXPECT_EQ(y, ref);
  // A weight beyond the largest half keeps the matrix in float: its result is the float one.
  Eigen::MatrixXf big = W;
  big(3, 4) = 70000.0f;
  const PackedMatrix P = pack_dense(big, WeightPrecision::kHalf);
  EXPECT_TRUE(P.half.empty());
  EXPECT_EQ(P.data.size(), packed_dense_size(30, 10));
  dense_forward(big.data(), 30, 10, x.data(), b.data(), ref.data(), DenseKernel::kAvx2);
  dense_forward(big, P, x.data(), b.data(), y.data());
  EXPECT_EQ(y, ref);
}

TEST(HalfPrecision, PackPrecisionScopeNestsAndRestores) {
  const Eigen::MatrixXf W = Eigen::MatrixXf::Random(40, 6);
  auto is_half = [&] { return !pack_dense(W).half.empty(); };
  EXPECT_FALSE(is_half());
  {
    const PackPrecisionScope half(WeightPrecision::kHalf);
    EXPECT_EQ(is_half(), dense_f16c_available());
    {
      const PackPrecisionScope f(WeightPrecision::kFloat);
      EXPECT_FALSE(is_half());
    }
    EXPECT_EQ(is_half(), dense_f16c_available());
  }
  EXPECT_FALSE(is_half());
  EXPECT_EQ(parse_weight_precision("half", "test"), WeightPrecision::kHalf);
  EXPECT_EQ(parse_weight_precision("float", "test"), WeightPrecision::kFloat);
  EXPECT_THROW(parse_weight_precision("int8", "test"), core::InputError);
  EXPECT_STREQ(to_string(WeightPrecision::kHalf), "half");
}

// The weight matrices of one dense net.
std::vector<Eigen::MatrixXf*> weight_matrices_of(Mlp* net) {
  std::vector<Eigen::MatrixXf*> out;
  for (DenseLayer& l : net->layers) out.push_back(&l.W);
  return out;
}

// Every weight matrix of the bundle (the ones packed_copies' copies are packed from).
std::vector<Eigen::MatrixXf*> weight_matrices(ModelBundle* b) {
  std::vector<Eigen::MatrixXf*> out;
  for_each_weight(b, [&](Eigen::MatrixXf& W, PackedMatrix&) { out.push_back(&W); });
  return out;
}

// pack_weights(kHalf) packs every layer of the marker net of every kind in half (the joint
// net stays float), and each step is the float step of the bundle whose marker-net weights are
// rounded to half, bit for bit (state too); the outputs differ from the float bundle's, by little.
TEST(HalfPrecision, PackWeightsHalfIsTheRoundedBundle) {
  const ModelBundle mlp = testing::random_bundle(3, true);
  const ModelBundle bundles[] = {mlp, testing::with_random_gru(mlp, {40}, 4, 0.01f, {30, 20}, true),
                                 testing::random_tcn_bundle(5)};
  for (const ModelBundle& b : bundles) {
    const std::string kind = to_string(b.marker_kind());
    ModelBundle half = b, rounded = b, full = b;
    pack_weights(&half, WeightPrecision::kHalf);
    // The marker net's weights in half; the joint net stays float.
    const std::vector<Eigen::MatrixXf*> joint_W = weight_matrices_of(&rounded.joint_net);
    for (Eigen::MatrixXf* W : weight_matrices(&rounded))
      if (std::find(joint_W.begin(), joint_W.end(), W) == joint_W.end())
        *W = W->unaryExpr([](float w) { return round_to_half(w); });
    pack_weights(&rounded);
    pack_weights(&full);
    const std::vector<PackedMatrix*> copies = packed_copies(&half);
    ASSERT_GE(copies.size(), 3u) << kind;
    const size_t n_joint = joint_W.size();  // for_each_weight visits the joint net first
    for (size_t i = 0; i < copies.size(); ++i) {
      const bool is_half = i >= n_joint && dense_f16c_available();
      EXPECT_EQ(!copies[i]->half.empty(), is_half) << kind << " matrix " << i;
      EXPECT_EQ(!copies[i]->data.empty(), dense_avx2_available() && !is_half) << kind << " matrix " << i;
    }
    if (!dense_f16c_available()) continue;
    std::vector<float> x(size_t(b.marker_net_inputs())), s0(size_t(b.marker_state_size()), 0.0f),
        s1 = s0, s2 = s0, y0(size_t(3 * b.num_markers())), y1 = y0, y2 = y0;
    std::vector<float> scratch(size_t(marker_net_scratch_size(b)));
    for (size_t i = 0; i < x.size(); ++i) x[i] = 0.01f * float(i % 7) - 0.02f;
    for (int t = 0; t < 3; ++t) {
      marker_net_step(half, x.data(), s0.data(), y0.data(), s0.data(), scratch.data());
      marker_net_step(rounded, x.data(), s1.data(), y1.data(), s1.data(), scratch.data());
      marker_net_step(full, x.data(), s2.data(), y2.data(), s2.data(), scratch.data());
      EXPECT_EQ(y0, y1) << kind << " frame " << t;
      EXPECT_EQ(s0, s1) << kind << " frame " << t;
      EXPECT_NE(y0, y2) << kind << " frame " << t;  // the half copies are what runs
      for (size_t i = 0; i < y0.size(); ++i)
        EXPECT_NEAR(y0[i], y2[i], 1e-3f * (1.0f + std::fabs(y2[i]))) << kind << " frame " << t;
    }
    const Eigen::VectorXf markers = Eigen::Map<Eigen::VectorXf>(y2.data(), Eigen::Index(y2.size()));
    EXPECT_EQ(mlp_forward(half.joint_net, half.joint_norm, markers),
              mlp_forward(full.joint_net, full.joint_norm, markers));  // float: unchanged
  }
}

}  // namespace
}  // namespace fingertrack::runtime::detail

namespace fingertrack::runtime::detail {
namespace {

// The GRU's gates with AVX-512 against Eigen's expressions: bit for bit where Eigen runs its
// packets (16-byte aligned buffers, H a multiple of 4), within 2 ulp where it computes the
// ends with libm's expf; over inputs that reach both clamps, the tiny-tanh branch and 0.
TEST(DenseKernel, GruGatesAreEigensPacketsBitForBit) {
  if (!dense_avx512_available()) GTEST_SKIP() << "no AVX-512 on this CPU";
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int H : {4, 16, 36, 128, 200, 7, 33}) {
    for (int offset : {0, 1, 3}) {
      alignas(64) static float gi_a[3 * 256 + 8], gi_b[3 * 256 + 8], gh[3 * 256 + 8], h[256 + 8];
      alignas(64) static float out_a[256 + 8], out_b[256 + 8];
      float* gia = gi_a + offset;
      float* gib = gi_b + offset;
      for (int i = 0; i < 3 * H; ++i) {
        const int kind = i % 7;
        const float v = kind == 0 ? 100.0f * u(rng) : kind == 1 ? 1e-4f * u(rng) : kind == 2 ? 0.0f : 6.0f * u(rng);
        gia[i] = gib[i] = v;
        gh[offset + i] = kind == 2 ? 0.0f : 3.0f * u(rng);
      }
      for (int i = 0; i < H; ++i) h[offset + i] = u(rng);
      gru_gates(gia, gh + offset, h + offset, H, out_a + offset, DenseKernel::kAuto);
      gru_gates(gib, gh + offset, h + offset, H, out_b + offset, DenseKernel::kPortable);
      const bool eigen_packets_only = offset == 0 && H % 4 == 0;
      for (int i = 0; i < H; ++i) {
        const float a = out_a[offset + i], b = out_b[offset + i];
        ASSERT_TRUE(std::isfinite(a)) << "H " << H << " i " << i;
        if (eigen_packets_only) {
          ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "H " << H << " i " << i << ": " << a << " vs " << b;
        } else {
          ASSERT_NEAR(a, b, 2.0f * std::numeric_limits<float>::epsilon() * std::max(1.0f, std::abs(b)))
              << "H " << H << " offset " << offset << " i " << i;
        }
      }
    }
  }
}

}  // namespace
}  // namespace fingertrack::runtime::detail
