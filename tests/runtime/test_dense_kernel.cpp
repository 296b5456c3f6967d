#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdio>
#include <utility>

#include "../../libs/runtime/src/dense_kernel.h"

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

}  // namespace
}  // namespace fingertrack::detail
