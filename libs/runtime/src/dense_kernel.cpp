#include "dense_kernel.h"

#include <Eigen/Core>
#include <algorithm>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FT_HAVE_AVX2_KERNEL 1
#endif

namespace fingertrack::detail {
namespace {

bool avx512_available();

// Blocks of 32 rows per chunk of the packed layout (pack_dense): 4 for the AVX-512 kernel, 1
// (the AVX2 kernel's own layout) without: block32 on a chunk of 4 reads 4 pieces of 128 bytes
// per column and ran a 384 x 128 layer 1.6x slower than on its own layout.
int chunk_blocks() { return avx512_available() ? 4 : 1; }

void dense_portable(const float* W, int rows, int cols, const float* x, const float* b,
                    float* y) {
  Eigen::Map<Eigen::VectorXf> out(y, rows);
  out.noalias() = Eigen::Map<const Eigen::MatrixXf>(W, rows, cols) *
                  Eigen::Map<const Eigen::VectorXf>(x, cols);
  out += Eigen::Map<const Eigen::VectorXf>(b, rows);
}

#ifdef FT_HAVE_AVX2_KERNEL
// 32 outputs held in 4 registers while the columns stream past: column j of the block at
// w + j * stride, each a broadcast of x[j] and 4 fused multiply-adds onto the bias.
__attribute__((target("avx2,fma"))) inline void block32(const float* w, size_t stride, int cols,
                                                       const float* x, const float* b, float* y) {
  __m256 a0 = _mm256_loadu_ps(b), a1 = _mm256_loadu_ps(b + 8);
  __m256 a2 = _mm256_loadu_ps(b + 16), a3 = _mm256_loadu_ps(b + 24);
  for (int j = 0; j < cols; ++j, w += stride) {
    const __m256 xj = _mm256_set1_ps(x[j]);
    a0 = _mm256_fmadd_ps(_mm256_loadu_ps(w), xj, a0);
    a1 = _mm256_fmadd_ps(_mm256_loadu_ps(w + 8), xj, a1);
    a2 = _mm256_fmadd_ps(_mm256_loadu_ps(w + 16), xj, a2);
    a3 = _mm256_fmadd_ps(_mm256_loadu_ps(w + 24), xj, a3);
  }
  _mm256_storeu_ps(y, a0);
  _mm256_storeu_ps(y + 8, a1);
  _mm256_storeu_ps(y + 16, a2);
  _mm256_storeu_ps(y + 24, a3);
}

// The build targets baseline x86-64 (SSE2: Debian's packages run everywhere), so Eigen's
// kernels are 4 wide without FMA. This one is compiled for AVX2 + FMA alone and chosen at run
// time: blocks of 32 outputs (block32) on W's columns, column-major.
__attribute__((target("avx2,fma"))) void dense_avx2(const float* W, int rows, int cols,
                                                    const float* x, const float* b, float* y) {
  int r = 0;
  for (; r + 32 <= rows; r += 32) block32(W + r, size_t(rows), cols, x, b + r, y + r);
  if (r < rows) {
    // The last 1-31 rows as one masked block of 4 registers: 4 independent chains of fused
    // multiply-adds. One register per 8 rows leaves the 27- or 26-row output layers
    // latency-bound, as slow as a 200-row layer.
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

// One chunk of NB blocks of 32 rows (pack_dense: per column its 32 NB rows contiguous) with
// AVX-512: 2 NB chains of 16 lanes. Per output the operations and their order are block32's
// (bit-identical); with NB = 4 (8 chains) a 200 x 200 layer ran 1.4x faster than block32 on
// this machine (Zen 5: scratch microbench), a lone block (2 chains) waits on the FMA latency.
// (Reading 4 separate 32-row blocks, 4 streams, was slower than block32 on 384-row layers.)
template <int NB>
__attribute__((target("avx512f"))) inline void chunk_avx512(const float* w, int cols,
                                                           const float* x, const float* b,
                                                           float* y) {
  __m512 a[2 * NB];
#pragma GCC unroll 8
  for (int k = 0; k < 2 * NB; ++k) a[k] = _mm512_loadu_ps(b + 16 * k);
  for (int j = 0; j < cols; ++j, w += 32 * NB) {
    const __m512 xj = _mm512_set1_ps(x[j]);
#pragma GCC unroll 8
    for (int k = 0; k < 2 * NB; ++k) a[k] = _mm512_fmadd_ps(_mm512_loadu_ps(w + 16 * k), xj, a[k]);
  }
#pragma GCC unroll 8
  for (int k = 0; k < 2 * NB; ++k) _mm512_storeu_ps(y + 16 * k, a[k]);
}

// The last block of the packed layout: NR registers of 8 rows, the weights padded with zeros,
// the bias and the outputs beyond `n` rows masked.
template <int NR>
__attribute__((target("avx2,fma"))) inline void packed_tail(const float* w, int n, int cols,
                                                            const float* x, const float* b,
                                                            float* y) {
  alignas(32) int lanes[32];
  for (int k = 0; k < 32; ++k) lanes[k] = k < n ? -1 : 0;
  __m256i m[NR];
  __m256 a[NR];
#pragma GCC unroll 4
  for (int k = 0; k < NR; ++k) {
    m[k] = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes + 8 * k));
    a[k] = _mm256_maskload_ps(b + 8 * k, m[k]);
  }
  for (int j = 0; j < cols; ++j, w += 8 * NR) {
    const __m256 xj = _mm256_set1_ps(x[j]);
#pragma GCC unroll 4
    for (int k = 0; k < NR; ++k) a[k] = _mm256_fmadd_ps(_mm256_loadu_ps(w + 8 * k), xj, a[k]);
  }
#pragma GCC unroll 4
  for (int k = 0; k < NR; ++k) _mm256_maskstore_ps(y + 8 * k, m[k], a[k]);
}

// dense_avx2 on pack_dense's layout: the same operations in the same order (bit-identical),
// but the weights stream from memory in order (column-major blocks of 32 rows read 128 bytes
// every `rows` floats, across cache lines that the neighbouring block reads again). avx512:
// each chunk with chunk_avx512; else block by block (block32 at the chunk's stride).
__attribute__((target("avx2,fma"))) void dense_avx2_packed(const float* P, int rows, int cols,
                                                           const float* x, const float* b,
                                                           float* y, bool avx512) {
  int r = 0;
  const float* w = P;
  const int chunk = chunk_blocks();
  while (r + 32 <= rows) {
    const int nb = std::min(chunk, (rows - r) / 32), h = 32 * nb;
    if (avx512) {
      switch (nb) {
        case 4: chunk_avx512<4>(w, cols, x, b + r, y + r); break;
        case 3: chunk_avx512<3>(w, cols, x, b + r, y + r); break;
        case 2: chunk_avx512<2>(w, cols, x, b + r, y + r); break;
        default: chunk_avx512<1>(w, cols, x, b + r, y + r); break;
      }
    } else {
      for (int k = 0; k < nb; ++k)
        block32(w + 32 * k, size_t(h), cols, x, b + r + 32 * k, y + r + 32 * k);
    }
    w += size_t(h) * size_t(cols);
    r += h;
  }
  const int n = rows - r;
  switch ((n + 7) / 8) {
    case 1: packed_tail<1>(w, n, cols, x, b + r, y + r); break;
    case 2: packed_tail<2>(w, n, cols, x, b + r, y + r); break;
    case 3: packed_tail<3>(w, n, cols, x, b + r, y + r); break;
    case 4: packed_tail<4>(w, n, cols, x, b + r, y + r); break;
    default: break;
  }
}
#endif

bool avx512_available() {
#ifdef FT_HAVE_AVX2_KERNEL
  static const bool available = dense_avx2_available() && __builtin_cpu_supports("avx512f");
  return available;
#else
  return false;
#endif
}

}  // namespace

bool dense_avx512_available() { return avx512_available(); }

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

size_t packed_dense_size(int rows, int cols) {
  const int tail = rows % 32;
  return size_t(rows - tail + (tail + 7) / 8 * 8) * size_t(cols);
}

PackedMatrix pack_dense(const Eigen::MatrixXf& W) {
  PackedMatrix P;
  if (!dense_avx2_available() || W.size() == 0) return P;
  const int rows = int(W.rows()), cols = int(W.cols());
  P.rows = rows;
  P.cols = cols;
  P.data.assign(packed_dense_size(rows, cols), 0.0f);
  float* p = P.data.data();
  for (int r = 0; r < rows;) {
    const int full = (rows - r) / 32;
    // A chunk of up to chunk_blocks() blocks of 32 rows, or the tail padded to a multiple of 8.
    const int n = full > 0 ? 32 * std::min(chunk_blocks(), full) : rows - r;
    const int width = full > 0 ? n : (n + 7) / 8 * 8;
    for (int j = 0; j < cols; ++j, p += width)
      for (int k = 0; k < n; ++k) p[k] = W(r + k, j);
    r += n;
  }
  return P;
}

void dense_forward(const Eigen::MatrixXf& W, const PackedMatrix& W_packed, const float* x,
                   const float* b, float* y, DenseKernel kernel) {
  const int rows = int(W.rows()), cols = int(W.cols());
#ifdef FT_HAVE_AVX2_KERNEL
  if (W_packed.rows == rows && W_packed.cols == cols &&
      W_packed.data.size() == packed_dense_size(rows, cols) && !W_packed.data.empty() &&
      dense_avx2_available()) {
    dense_avx2_packed(W_packed.data.data(), rows, cols, x, b, y,
                      kernel == DenseKernel::kAuto && dense_avx512_available());
    return;
  }
#endif
  dense_forward(W.data(), rows, cols, x, b, y);
}

}  // namespace fingertrack::detail
