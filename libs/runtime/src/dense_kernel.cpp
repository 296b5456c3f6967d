#include "dense_kernel.h"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <utility>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FT_HAVE_AVX2_KERNEL 1
#endif

namespace fingertrack::runtime::detail {
namespace {

bool avx512_available();

// The packed layout (pack_dense) in chunks of rows, each stored column after column: per
// column the chunk's `rows` weights, padded with zeros to `stride`. With AVX-512: chunks of up
// to 16 registers of 16 rows, the registers shared evenly among as few chunks as possible (200
// rows: one chunk of 13 registers, the last one 8 rows wide; 384: 12 + 12), so that a layer
// of 128 rows or more runs as 8-16 chains of fused multiply-adds at once: the chunks of 4 x 32
// rows and the separate tail of round 1 ran a 200-row layer as 8, then 4, then 1 chain, the
// last two waiting on the FMA latency. Without AVX-512 (the AVX2 kernel's own layout): blocks of 32
// rows, then the last 1-31 rows padded to a multiple of 8 (block32 on wider chunks reads
// pieces of 128 bytes per column: a 384 x 128 layer ran 1.6x slower than on this layout).
struct Chunk {
  int rows, stride;
};
Chunk chunk_at(int rows, int r) {
  const int left = rows - r;
  if (avx512_available()) {
    const int regs = (left + 15) / 16, chunks = (regs + 15) / 16;
    const int here = (regs + chunks - 1) / chunks;
    return {std::min(left, 16 * here), 16 * here};
  }
  if (left >= 32) return {32, 32};
  return {left, (left + 7) / 8 * 8};
}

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

// One chunk of the AVX-512 layout (chunk_at: `n` rows of NR registers, the last one masked
// beyond n): NR chains of 16 lanes. Per output the operations and their order are block32's
// (bit-identical). Float and half weights (each load converted exactly, vcvtph2ps: the
// result is the float kernel's on round_to_half(W), bit for bit); accumulation in float.
// (g++ 12 warns about the _mm512_undefined_ps inside _mm512_cvtph_ps: a false positive, the
// mask keeps every lane.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f"))) inline __m512 load16(const float* w) {
  return _mm512_loadu_ps(w);
}
__attribute__((target("avx512f"))) inline __m512 load16(const uint16_t* w) {
  return _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(w)));
}
template <int NR, typename T>
__attribute__((target("avx512f"))) void chunk_avx512(const T* w, int n, int cols, const float* x,
                                                    const float* b, float* y) {
  const __mmask16 last = __mmask16((1u << (n - 16 * (NR - 1))) - 1u);
  __m512 a[NR];
#pragma GCC unroll 16
  for (int k = 0; k < NR - 1; ++k) a[k] = _mm512_loadu_ps(b + 16 * k);
  a[NR - 1] = _mm512_maskz_loadu_ps(last, b + 16 * (NR - 1));
  for (int j = 0; j < cols; ++j, w += 16 * NR) {
    const __m512 xj = _mm512_set1_ps(x[j]);
#pragma GCC unroll 16
    for (int k = 0; k < NR; ++k) a[k] = _mm512_fmadd_ps(load16(w + 16 * k), xj, a[k]);
  }
#pragma GCC unroll 16
  for (int k = 0; k < NR - 1; ++k) _mm512_storeu_ps(y + 16 * k, a[k]);
  _mm512_mask_storeu_ps(y + 16 * (NR - 1), last, a[NR - 1]);
}
#pragma GCC diagnostic pop

__attribute__((target("avx2,fma"))) inline __m256 load8(const float* w) {
  return _mm256_loadu_ps(w);
}
__attribute__((target("avx2,fma,f16c"))) inline __m256 load8(const uint16_t* w) {
  return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(w)));
}

// Rows of a packed chunk without AVX-512 (on either layout: the chunk's column stride apart):
// blocks of 32 as block32, the last 1-31 rows in NR registers of 8, the bias and the outputs
// beyond `n` masked (the weights are padded with zeros).
template <typename T>
__attribute__((target("avx2,fma,f16c"))) void block32_packed(const T* w, size_t stride, int cols,
                                                            const float* x, const float* b,
                                                            float* y) {
  __m256 a0 = _mm256_loadu_ps(b), a1 = _mm256_loadu_ps(b + 8);
  __m256 a2 = _mm256_loadu_ps(b + 16), a3 = _mm256_loadu_ps(b + 24);
  for (int j = 0; j < cols; ++j, w += stride) {
    const __m256 xj = _mm256_set1_ps(x[j]);
    a0 = _mm256_fmadd_ps(load8(w), xj, a0);
    a1 = _mm256_fmadd_ps(load8(w + 8), xj, a1);
    a2 = _mm256_fmadd_ps(load8(w + 16), xj, a2);
    a3 = _mm256_fmadd_ps(load8(w + 24), xj, a3);
  }
  _mm256_storeu_ps(y, a0);
  _mm256_storeu_ps(y + 8, a1);
  _mm256_storeu_ps(y + 16, a2);
  _mm256_storeu_ps(y + 24, a3);
}
template <int NR, typename T>
__attribute__((target("avx2,fma,f16c"))) void packed_tail(const T* w, size_t stride, int n,
                                                         int cols, const float* x, const float* b,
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
  for (int j = 0; j < cols; ++j, w += stride) {
    const __m256 xj = _mm256_set1_ps(x[j]);
#pragma GCC unroll 4
    for (int k = 0; k < NR; ++k) a[k] = _mm256_fmadd_ps(load8(w + 8 * k), xj, a[k]);
  }
#pragma GCC unroll 4
  for (int k = 0; k < NR; ++k) _mm256_maskstore_ps(y + 8 * k, m[k], a[k]);
}

template <typename T, int... I>
constexpr auto chunk_kernels(std::integer_sequence<int, I...>) {
  return std::array<void (*)(const T*, int, int, const float*, const float*, float*),
                    sizeof...(I)>{&chunk_avx512<I + 1, T>...};
}

// dense_avx2 on pack_dense's layout, float or half weights: the same operations in the same
// order per output (bit-identical), the weights streaming from memory in order (column-major
// blocks of 32 rows read 128 bytes every `rows` floats, across cache lines that the
// neighbouring block reads again). avx512: each chunk with chunk_avx512; else the chunk's
// blocks of 32 and its last rows with the AVX2 kernels at the chunk's stride. The half
// instantiation runs only where the CPU has F16C (dense_forward), the float one never
// executes an F16C instruction.
template <typename T>
__attribute__((target("avx2,fma,f16c"))) void dense_packed(const T* P, int rows, int cols,
                                                          const float* x, const float* b,
                                                          float* y, bool avx512) {
  static constexpr auto kChunk = chunk_kernels<T>(std::make_integer_sequence<int, 16>());
  const T* w = P;
  for (int r = 0; r < rows;) {
    const Chunk c = chunk_at(rows, r);
    if (avx512) {
      kChunk[c.stride / 16 - 1](w, c.rows, cols, x, b + r, y + r);
    } else {
      int k = 0;
      for (; k + 32 <= c.rows; k += 32)
        block32_packed(w + k, size_t(c.stride), cols, x, b + r + k, y + r + k);
      const int n = c.rows - k;
      const size_t s = size_t(c.stride);
      switch ((n + 7) / 8) {
        case 1: packed_tail<1>(w + k, s, n, cols, x, b + r + k, y + r + k); break;
        case 2: packed_tail<2>(w + k, s, n, cols, x, b + r + k, y + r + k); break;
        case 3: packed_tail<3>(w + k, s, n, cols, x, b + r + k, y + r + k); break;
        case 4: packed_tail<4>(w + k, s, n, cols, x, b + r + k, y + r + k); break;
        default: break;
      }
    }
    w += size_t(c.stride) * size_t(cols);
    r += c.rows;
  }
}

// Eigen's pexp_float (GenericPacketMathFunctions.h) and generic_fast_tanh_float
// (MathFunctionsImpl.h) as the build's SSE2 packets run them (pmadd = a multiply, then an
// add: the build has no FMA), 16 lanes at a time. fp-contract off: fused multiply-adds
// would round differently.
// (g++ 12: the same false positive -Wmaybe-uninitialized as load16's, in min / max /
// roundscale / scalef.)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f"))) inline __m512 madd(__m512 a, __m512 b, __m512 c) {
  return _mm512_add_ps(_mm512_mul_ps(a, b), c);
}
__attribute__((target("avx512f"))) inline __m512 exp16(__m512 x0) {
  const __m512 x = _mm512_max_ps(_mm512_min_ps(x0, _mm512_set1_ps(88.723f)), _mm512_set1_ps(-88.723f));
  const __m512 m = _mm512_roundscale_ps(madd(x, _mm512_set1_ps(1.44269504088896341f), _mm512_set1_ps(0.5f)),
                                        _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  __m512 r = madd(m, _mm512_set1_ps(-0.693359375f), x);
  r = madd(m, _mm512_set1_ps(2.12194440e-4f), r);
  const __m512 r2 = _mm512_mul_ps(r, r), r3 = _mm512_mul_ps(r2, r);
  __m512 y = madd(_mm512_set1_ps(1.9875691500E-4f), r, _mm512_set1_ps(1.3981999507E-3f));
  __m512 y1 = madd(_mm512_set1_ps(4.1665795894E-2f), r, _mm512_set1_ps(1.6666665459E-1f));
  const __m512 y2 = _mm512_add_ps(r, _mm512_set1_ps(1.0f));
  y = madd(y, r, _mm512_set1_ps(8.3334519073E-3f));
  y1 = madd(y1, r, _mm512_set1_ps(5.0000001201E-1f));
  y = madd(y, r3, y1);
  y = madd(y, r2, y2);
  // 2^m y: Eigen's pldexp multiplies by 2^(3 floor(m / 4)) (exact: normal here) and then by
  // the rest, one rounding as scalef's.
  return _mm512_max_ps(_mm512_scalef_ps(y, m), x0);
}
__attribute__((target("avx512f"))) inline __m512 tanh16(__m512 a) {
  const __m512 c = _mm512_set1_ps(7.90531110763549805f);  // Eigen's clamp without FMA
  const __m512 x = _mm512_max_ps(_mm512_min_ps(a, c), _mm512_sub_ps(_mm512_setzero_ps(), c));
  const __m512 abs_a = _mm512_castsi512_ps(_mm512_and_si512(_mm512_castps_si512(a), _mm512_set1_epi32(0x7fffffff)));
  const __mmask16 tiny = _mm512_cmp_ps_mask(abs_a, _mm512_set1_ps(0.0004f), _CMP_LT_OQ);
  const __m512 x2 = _mm512_mul_ps(x, x);
  __m512 p = madd(x2, _mm512_set1_ps(-2.76076847742355e-16f), _mm512_set1_ps(2.00018790482477e-13f));
  p = madd(x2, p, _mm512_set1_ps(-8.60467152213735e-11f));
  p = madd(x2, p, _mm512_set1_ps(5.12229709037114e-08f));
  p = madd(x2, p, _mm512_set1_ps(1.48572235717979e-05f));
  p = madd(x2, p, _mm512_set1_ps(6.37261928875436e-04f));
  p = madd(x2, p, _mm512_set1_ps(4.89352455891786e-03f));
  p = _mm512_mul_ps(x, p);
  __m512 q = madd(x2, _mm512_set1_ps(1.19825839466702e-06f), _mm512_set1_ps(1.18534705686654e-04f));
  q = madd(x2, q, _mm512_set1_ps(2.26843463243900e-03f));
  q = madd(x2, q, _mm512_set1_ps(4.89352518554385e-03f));
  return _mm512_mask_blend_ps(tiny, _mm512_div_ps(p, q), x);
}
__attribute__((target("avx512f"))) void gru_gates_avx512(float* gi, const float* gh, const float* h,
                                                       int H, float* h_out) {
  const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
  auto sigmoid = [&](__m512 v) {
    return _mm512_div_ps(one, _mm512_add_ps(one, exp16(_mm512_sub_ps(zero, v))));
  };
  for (int i = 0; i < H; i += 16) {
    const __mmask16 k = H - i >= 16 ? __mmask16(0xffff) : __mmask16((1u << (H - i)) - 1u);
    const __m512 r = sigmoid(_mm512_add_ps(_mm512_maskz_loadu_ps(k, gi + i), _mm512_maskz_loadu_ps(k, gh + i)));
    const __m512 z = sigmoid(_mm512_add_ps(_mm512_maskz_loadu_ps(k, gi + H + i), _mm512_maskz_loadu_ps(k, gh + H + i)));
    const __m512 n = tanh16(_mm512_add_ps(_mm512_maskz_loadu_ps(k, gi + 2 * H + i),
                                          _mm512_mul_ps(r, _mm512_maskz_loadu_ps(k, gh + 2 * H + i))));
    const __m512 out = _mm512_add_ps(_mm512_mul_ps(_mm512_sub_ps(one, z), n),
                                     _mm512_mul_ps(z, _mm512_maskz_loadu_ps(k, h + i)));
    _mm512_mask_storeu_ps(h_out + i, k, out);
  }
}
#pragma GCC diagnostic pop
#pragma GCC pop_options
#endif

void gru_gates_eigen(float* gi, const float* gh, const float* h, int H, float* h_out) {
  Eigen::Map<Eigen::ArrayXf> r(gi, H), z(gi + H, H), n(gi + 2 * H, H);
  const Eigen::Map<const Eigen::ArrayXf> hr(gh, H), hz(gh + H, H), hn(gh + 2 * H, H);
  const Eigen::Map<const Eigen::ArrayXf> hh(h, H);
  r = (1.0f + (-(r + hr)).exp()).inverse();
  z = (1.0f + (-(z + hz)).exp()).inverse();
  n = (n + r * hn).tanh();
  Eigen::Map<Eigen::ArrayXf>(h_out, H) = (1.0f - z) * n + z * hh;
}

// What pack_dense(W) packs in: the innermost PackPrecisionScope's precision on this thread.
thread_local WeightPrecision g_pack_precision = WeightPrecision::kFloat;

// Writes W in the packed layout into p (packed_dense_size values, zeros for the padding).
template <typename T, typename Convert>
void pack_layout(const Eigen::MatrixXf& W, T* p, Convert convert) {
  const int rows = int(W.rows()), cols = int(W.cols());
  for (int r = 0; r < rows;) {
    const Chunk c = chunk_at(rows, r);
    for (int j = 0; j < cols; ++j, p += c.stride)
      for (int k = 0; k < c.rows; ++k) p[k] = convert(W(r + k, j));
    r += c.rows;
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

void gru_gates(float* gi, const float* gh, const float* h, int H, float* h_out, DenseKernel kernel) {
#ifdef FT_HAVE_AVX2_KERNEL
  if (kernel == DenseKernel::kAuto && dense_avx512_available()) {
    gru_gates_avx512(gi, gh, h, H, h_out);
    return;
  }
#endif
  (void)kernel;
  gru_gates_eigen(gi, gh, h, H, h_out);
}

size_t packed_dense_size(int rows, int cols) {
  // chunk_at's strides summed: every 16-row register (AVX-512), or the blocks of 32 and the
  // tail padded to 8.
  if (avx512_available()) return size_t((rows + 15) / 16 * 16) * size_t(cols);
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
    dense_packed(W_packed.half.data(), rows, cols, x, b, y,
                 kernel == DenseKernel::kAuto && dense_avx512_available());
    return;
  }
  if (W_packed.rows == rows && W_packed.cols == cols &&
      W_packed.data.size() == packed_dense_size(rows, cols) && !W_packed.data.empty() &&
      dense_avx2_available()) {
    dense_packed(W_packed.data.data(), rows, cols, x, b, y,
                 kernel == DenseKernel::kAuto && dense_avx512_available());
    return;
  }
#endif
  dense_forward(W.data(), rows, cols, x, b, y);
}

}  // namespace fingertrack::runtime::detail
