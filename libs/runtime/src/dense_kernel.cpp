#include "dense_kernel.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FT_HAVE_AVX2_KERNEL 1
#endif

namespace fingertrack::runtime::detail {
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

// Half-precision weights (PackedMatrix::half, the same layout): the float kernels above with
// each load converted exactly (vcvtph2ps), the same operations in the same order per output,
// so the result is theirs on round_to_half(W), bit for bit. Accumulation stays float.
// (g++ 12 warns about the _mm512_undefined_ps inside _mm512_cvtph_ps: a false positive, the
// mask keeps every lane.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
template <int NB>
__attribute__((target("avx512f"))) inline void chunk_avx512_half(const uint16_t* w, int cols,
                                                                const float* x, const float* b,
                                                                float* y) {
  __m512 a[2 * NB];
#pragma GCC unroll 8
  for (int k = 0; k < 2 * NB; ++k) a[k] = _mm512_loadu_ps(b + 16 * k);
  for (int j = 0; j < cols; ++j, w += 32 * NB) {
    const __m512 xj = _mm512_set1_ps(x[j]);
#pragma GCC unroll 8
    for (int k = 0; k < 2 * NB; ++k)
      a[k] = _mm512_fmadd_ps(
          _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(w + 16 * k))), xj,
          a[k]);
  }
#pragma GCC unroll 8
  for (int k = 0; k < 2 * NB; ++k) _mm512_storeu_ps(y + 16 * k, a[k]);
}
#pragma GCC diagnostic pop

__attribute__((target("avx2,fma,f16c"))) inline __m256 load8_half(const uint16_t* w) {
  return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w)));
}

__attribute__((target("avx2,fma,f16c"))) inline void block32_half(const uint16_t* w,
                                                                 size_t stride, int cols,
                                                                 const float* x, const float* b,
                                                                 float* y) {
  __m256 a0 = _mm256_loadu_ps(b), a1 = _mm256_loadu_ps(b + 8);
  __m256 a2 = _mm256_loadu_ps(b + 16), a3 = _mm256_loadu_ps(b + 24);
  for (int j = 0; j < cols; ++j, w += stride) {
    const __m256 xj = _mm256_set1_ps(x[j]);
    a0 = _mm256_fmadd_ps(load8_half(w), xj, a0);
    a1 = _mm256_fmadd_ps(load8_half(w + 8), xj, a1);
    a2 = _mm256_fmadd_ps(load8_half(w + 16), xj, a2);
    a3 = _mm256_fmadd_ps(load8_half(w + 24), xj, a3);
  }
  _mm256_storeu_ps(y, a0);
  _mm256_storeu_ps(y + 8, a1);
  _mm256_storeu_ps(y + 16, a2);
  _mm256_storeu_ps(y + 24, a3);
}

template <int NR>
__attribute__((target("avx2,fma,f16c"))) inline void packed_tail_half(const uint16_t* w, int n,
                                                                     int cols, const float* x,
                                                                     const float* b, float* y) {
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
    for (int k = 0; k < NR; ++k) a[k] = _mm256_fmadd_ps(load8_half(w + 8 * k), xj, a[k]);
  }
#pragma GCC unroll 4
  for (int k = 0; k < NR; ++k) _mm256_maskstore_ps(y + 8 * k, m[k], a[k]);
}

// dense_avx2_packed on half weights.
__attribute__((target("avx2,fma,f16c"))) void dense_half_packed(const uint16_t* P, int rows,
                                                                int cols, const float* x,
                                                                const float* b, float* y,
                                                                bool avx512) {
  int r = 0;
  const uint16_t* w = P;
  const int chunk = chunk_blocks();
  while (r + 32 <= rows) {
    const int nb = std::min(chunk, (rows - r) / 32), h = 32 * nb;
    if (avx512) {
      switch (nb) {
        case 4: chunk_avx512_half<4>(w, cols, x, b + r, y + r); break;
        case 3: chunk_avx512_half<3>(w, cols, x, b + r, y + r); break;
        case 2: chunk_avx512_half<2>(w, cols, x, b + r, y + r); break;
        default: chunk_avx512_half<1>(w, cols, x, b + r, y + r); break;
      }
    } else {
      for (int k = 0; k < nb; ++k)
        block32_half(w + 32 * k, size_t(h), cols, x, b + r + 32 * k, y + r + 32 * k);
    }
    w += size_t(h) * size_t(cols);
    r += h;
  }
  const int n = rows - r;
  switch ((n + 7) / 8) {
    case 1: packed_tail_half<1>(w, n, cols, x, b + r, y + r); break;
    case 2: packed_tail_half<2>(w, n, cols, x, b + r, y + r); break;
    case 3: packed_tail_half<3>(w, n, cols, x, b + r, y + r); break;
    case 4: packed_tail_half<4>(w, n, cols, x, b + r, y + r); break;
    default: break;
  }
}
#endif

// What pack_dense(W) packs in: the innermost PackPrecisionScope's precision on this thread.
thread_local WeightPrecision g_pack_precision = WeightPrecision::kFloat;

// Writes W in the packed layout into p (packed_dense_size values, zeros for the padding).
template <typename T, typename Convert>
void pack_layout(const Eigen::MatrixXf& W, T* p, Convert convert) {
  const int rows = int(W.rows()), cols = int(W.cols());
  for (int r = 0; r < rows;) {
    const int full = (rows - r) / 32;
    // A chunk of up to chunk_blocks() blocks of 32 rows, or the tail padded to a multiple of 8.
    const int n = full > 0 ? 32 * std::min(chunk_blocks(), full) : rows - r;
    const int width = full > 0 ? n : (n + 7) / 8 * 8;
    for (int j = 0; j < cols; ++j, p += width)
      for (int k = 0; k < n; ++k) p[k] = convert(W(r + k, j));
    r += n;
  }
}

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

bool dense_f16c_available() {
#ifdef FT_HAVE_AVX2_KERNEL
  static const bool available = dense_avx2_available() && __builtin_cpu_supports("f16c");
  return available;
#else
  return false;
#endif
}

uint16_t float_to_half(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  const uint16_t sign = uint16_t((u >> 16) & 0x8000u);
  const uint32_t a = u & 0x7fffffffu;
  if (a >= 0x7f800000u) return uint16_t(sign | 0x7c00u | (a > 0x7f800000u ? 0x200u : 0u));
  if (a >= 0x477ff000u) return uint16_t(sign | 0x7c00u);  // >= 65520 rounds to infinity
  if (a < 0x38800000u) {
    // Below 2^-14: a multiple of the smallest subnormal 2^-24 (x * 2^24 is exact; nearbyint
    // rounds to even in the default rounding mode).
    float m;
    std::memcpy(&m, &a, sizeof m);
    return uint16_t(sign | uint16_t(std::nearbyint(m * 0x1p24f)));
  }
  // Normal: round the 23-bit mantissa to 10 bits, to nearest even (a carry moves into the
  // exponent correctly), then rebias the exponent from 127 to 15.
  const uint32_t rounded = a + 0xfffu + ((a >> 13) & 1u);
  return uint16_t(sign | uint16_t((rounded - (112u << 23)) >> 13));
}

float half_to_float(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
  if (e == 0) {
    const float v = float(m) * 0x1p-24f;  // zero or subnormal, exact
    return sign ? -v : v;
  }
  const uint32_t u = sign | (e == 31 ? (0xffu << 23) | (m << 13) : ((e + 112u) << 23) | (m << 13));
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

float round_to_half(float x) { return half_to_float(float_to_half(x)); }

PackPrecisionScope::PackPrecisionScope(WeightPrecision p) : saved_(g_pack_precision) {
  g_pack_precision = p;
}
PackPrecisionScope::~PackPrecisionScope() { g_pack_precision = saved_; }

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

PackedMatrix pack_dense(const Eigen::MatrixXf& W, WeightPrecision precision) {
  PackedMatrix P;
  if (!dense_avx2_available() || W.size() == 0) return P;
  const int rows = int(W.rows()), cols = int(W.cols());
  P.rows = rows;
  P.cols = cols;
  const size_t size = packed_dense_size(rows, cols);
  if (precision == WeightPrecision::kHalf && dense_f16c_available() &&
      W.cwiseAbs().maxCoeff() <= 65504.0f) {
    P.half.assign(size, 0);
    pack_layout(W, P.half.data(), float_to_half);
  } else {
    P.data.assign(size, 0.0f);
    pack_layout(W, P.data.data(), [](float w) { return w; });
  }
  return P;
}

PackedMatrix pack_dense(const Eigen::MatrixXf& W) { return pack_dense(W, g_pack_precision); }

void dense_forward(const Eigen::MatrixXf& W, const PackedMatrix& W_packed, const float* x,
                   const float* b, float* y, DenseKernel kernel) {
  const int rows = int(W.rows()), cols = int(W.cols());
#ifdef FT_HAVE_AVX2_KERNEL
  if (W_packed.rows == rows && W_packed.cols == cols &&
      W_packed.half.size() == packed_dense_size(rows, cols) && !W_packed.half.empty() &&
      dense_f16c_available()) {
    dense_half_packed(W_packed.half.data(), rows, cols, x, b, y,
                      kernel == DenseKernel::kAuto && dense_avx512_available());
    return;
  }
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

}  // namespace fingertrack::runtime::detail
