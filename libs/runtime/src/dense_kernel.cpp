#include "dense_kernel.h"

#include <Eigen/Core>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FT_HAVE_AVX2_KERNEL 1
#endif

namespace fingertrack::detail {
namespace {

void dense_portable(const float* W, int rows, int cols, const float* x, const float* b,
                    float* y) {
  Eigen::Map<Eigen::VectorXf> out(y, rows);
  out.noalias() = Eigen::Map<const Eigen::MatrixXf>(W, rows, cols) *
                  Eigen::Map<const Eigen::VectorXf>(x, cols);
  out += Eigen::Map<const Eigen::VectorXf>(b, rows);
}

#ifdef FT_HAVE_AVX2_KERNEL
// The build targets baseline x86-64 (SSE2: Debian's packages run everywhere), so Eigen's
// kernels are 4 wide without FMA. This one is compiled for AVX2 + FMA alone and chosen at run
// time: blocks of 32 outputs held in 4 registers while the columns stream past, each column
// a broadcast of x[j] and 4 fused multiply-adds.
__attribute__((target("avx2,fma"))) void dense_avx2(const float* W, int rows, int cols,
                                                    const float* x, const float* b, float* y) {
  int r = 0;
  for (; r + 32 <= rows; r += 32) {
    __m256 a0 = _mm256_loadu_ps(b + r), a1 = _mm256_loadu_ps(b + r + 8);
    __m256 a2 = _mm256_loadu_ps(b + r + 16), a3 = _mm256_loadu_ps(b + r + 24);
    const float* w = W + r;
    for (int j = 0; j < cols; ++j, w += rows) {
      const __m256 xj = _mm256_set1_ps(x[j]);
      a0 = _mm256_fmadd_ps(_mm256_loadu_ps(w), xj, a0);
      a1 = _mm256_fmadd_ps(_mm256_loadu_ps(w + 8), xj, a1);
      a2 = _mm256_fmadd_ps(_mm256_loadu_ps(w + 16), xj, a2);
      a3 = _mm256_fmadd_ps(_mm256_loadu_ps(w + 24), xj, a3);
    }
    _mm256_storeu_ps(y + r, a0);
    _mm256_storeu_ps(y + r + 8, a1);
    _mm256_storeu_ps(y + r + 16, a2);
    _mm256_storeu_ps(y + r + 24, a3);
  }
  if (r < rows) {
    // The last 1-31 rows as one masked block of 4 registers. With a register per 8 rows, or a
    // scalar loop, the 27 marker or 26 angle outputs were one serial chain of fused
    // multiply-adds per register and cost as much as a 200-row layer.
    alignas(32) int lanes[32];
    for (int k = 0; k < 32; ++k) lanes[k] = k < rows - r ? -1 : 0;
    const __m256i m0 = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes));
    const __m256i m1 = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes + 8));
    const __m256i m2 = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes + 16));
    const __m256i m3 = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes + 24));
    __m256 a0 = _mm256_maskload_ps(b + r, m0), a1 = _mm256_maskload_ps(b + r + 8, m1);
    __m256 a2 = _mm256_maskload_ps(b + r + 16, m2), a3 = _mm256_maskload_ps(b + r + 24, m3);
    const float* w = W + r;
    for (int j = 0; j < cols; ++j, w += rows) {  // masked-off lanes are never read
      const __m256 xj = _mm256_set1_ps(x[j]);
      a0 = _mm256_fmadd_ps(_mm256_maskload_ps(w, m0), xj, a0);
      a1 = _mm256_fmadd_ps(_mm256_maskload_ps(w + 8, m1), xj, a1);
      a2 = _mm256_fmadd_ps(_mm256_maskload_ps(w + 16, m2), xj, a2);
      a3 = _mm256_fmadd_ps(_mm256_maskload_ps(w + 24, m3), xj, a3);
    }
    _mm256_maskstore_ps(y + r, m0, a0);
    _mm256_maskstore_ps(y + r + 8, m1, a1);
    _mm256_maskstore_ps(y + r + 16, m2, a2);
    _mm256_maskstore_ps(y + r + 24, m3, a3);
  }
}
#endif

}  // namespace

bool dense_avx2_available() {
#ifdef FT_HAVE_AVX2_KERNEL
  static const bool available = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return available;
#else
  return false;
#endif
}

void dense_forward(const float* W, int rows, int cols, const float* x, const float* b, float* y,
                   DenseKernel kernel) {
#ifdef FT_HAVE_AVX2_KERNEL
  if (kernel != DenseKernel::kPortable && dense_avx2_available()) {
    dense_avx2(W, rows, cols, x, b, y);
    return;
  }
#endif
  (void)kernel;
  dense_portable(W, rows, cols, x, b, y);
}

}  // namespace fingertrack::detail
