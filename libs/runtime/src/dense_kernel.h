#pragma once
// y = W x + b for one dense layer, W column-major (rows x cols): the runtime's per-frame hot
// spot. Private to the runtime.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "fingertrack/runtime/model_bundle.h"  // PackedMatrix

namespace fingertrack::runtime::detail {

enum class DenseKernel { kAuto, kPortable, kAvx2 };

// kAuto: the AVX2 + FMA kernel when the CPU has both (checked once), else the portable one.
// kAvx2 on a CPU without it falls back to the portable kernel. No allocation.
void dense_forward(const float* W, int rows, int cols, const float* x, const float* b, float* y,
                   DenseKernel kernel = DenseKernel::kAuto);

// Whether kAuto uses the AVX2 kernel on this machine; whether the packed kernel's kAuto also
// runs its full blocks with AVX-512 (avx512f, checked once).
bool dense_avx2_available();
bool dense_avx512_available();

// Whether the CPU converts half precision (F16C, with the AVX2 kernel): what kHalf needs.
bool dense_f16c_available();

// IEEE half precision, round to nearest even (software; the same as F16C's conversion):
// overflow gives infinity, values below 2^-14 the half's subnormals. round_to_half(x) =
// half_to_float(float_to_half(x)), what the half kernels multiply by in place of x.
uint16_t float_to_half(float x);
float half_to_float(uint16_t h);
float round_to_half(float x);

// W in the order the packed kernels read it: chunks of rows, each column after column, padded
// with zero rows (packed_dense_size values). With AVX-512: chunks of up to 256 rows, the
// layer's 16-row registers shared evenly among the fewest chunks, each padded to a multiple
// of 16; without: blocks of 32 rows, then the last 1-31 rows padded to a multiple of 8. Empty without the AVX2 kernel. The
// layout follows the CPU: a copy is for the process that packed it. kHalf: the same layout
// in PackedMatrix::half (data empty) where the CPU has F16C and every |w| <= 65504 (the
// largest half), else float.
PackedMatrix pack_dense(const Eigen::MatrixXf& W, WeightPrecision precision);
// In the precision of the innermost PackPrecisionScope alive on this thread (float outside
// any): how pack_weights reaches the kinds' pack functions without a parameter each.
PackedMatrix pack_dense(const Eigen::MatrixXf& W);
size_t packed_dense_size(int rows, int cols);

class PackPrecisionScope {
 public:
  explicit PackPrecisionScope(WeightPrecision p);
  ~PackPrecisionScope();
  PackPrecisionScope(const PackPrecisionScope&) = delete;
  PackPrecisionScope& operator=(const PackPrecisionScope&) = delete;

 private:
  WeightPrecision saved_;
};

// A layer with its packed copy (pack_dense of W, or empty): the same result as
// dense_forward(W.data(), ...), bit for bit, faster with the copy. A copy packed from another
// shape is ignored, and so is any copy on a CPU without the AVX2 kernel (or, in half, F16C).
// kernel: kAuto uses AVX-512 where the CPU has it (the same operations per output, so the
// same bits), kAvx2 not. A half copy: bit for bit the float kernels' result on W with every
// weight rounded (round_to_half).
void dense_forward(const Eigen::MatrixXf& W, const PackedMatrix& W_packed, const float* x,
                   const float* b, float* y, DenseKernel kernel = DenseKernel::kAuto);

// A GRU layer's gates after its two products: gi = W_ih x + b_ih and gh = W_hh h + b_hh, each
// r | z | n of H values (torch's order); h_out = (1 - z) n + z h with r, z = sigmoid(gi + gh)
// and n = tanh(gi_n + r gh_n). gi may be overwritten; h_out may be h. kAuto: with AVX-512 (where
// the CPU has it) 16 lanes wide, Eigen's packet algorithms (Cephes' exp, the rational tanh)
// in the same operations and order: bit for bit what Eigen's 4-wide packets compute; Eigen
// itself computes the 1-3 elements before a 16-byte boundary and after the last packet with
// libm's expf (~1 ulp apart). kPortable / kAvx2: Eigen's array expressions.
void gru_gates(float* gi, const float* gh, const float* h, int H, float* h_out,
               DenseKernel kernel = DenseKernel::kAuto);

}  // namespace fingertrack::runtime::detail
