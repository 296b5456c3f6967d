#pragma once
// y = W x + b for one dense layer, W column-major (rows x cols): the runtime's per-frame hot
// spot. Private to the runtime.
#include <Eigen/Core>
#include <cstddef>

#include "fingertrack/runtime/model_bundle.h"  // PackedMatrix

namespace fingertrack::detail {

enum class DenseKernel { kAuto, kPortable, kAvx2 };

// kAuto: the AVX2 + FMA kernel when the CPU has both (checked once), else the portable one.
// kAvx2 on a CPU without it falls back to the portable kernel. No allocation.
void dense_forward(const float* W, int rows, int cols, const float* x, const float* b, float* y,
                   DenseKernel kernel = DenseKernel::kAuto);

// Whether kAuto uses the AVX2 kernel on this machine; whether the packed kernel's kAuto also
// runs its full blocks with AVX-512 (avx512f, checked once).
bool dense_avx2_available();
bool dense_avx512_available();

// W in the order the packed kernels read it: chunks of up to 4 blocks of 32 rows (h = 32,
// 64, 96 or 128 rows; blocks of 32 alone on a CPU without AVX-512), each chunk column after
// column (h floats each); then the last 1-31 rows, column after column, padded with zero
// rows to a multiple of 8 (packed_dense_size floats). Empty without the AVX2 kernel. The
// layout follows the CPU: a copy is for the process that packed it.
PackedMatrix pack_dense(const Eigen::MatrixXf& W);
size_t packed_dense_size(int rows, int cols);

// A layer with its packed copy (pack_dense of W, or empty): the same result as
// dense_forward(W.data(), ...), bit for bit, faster with the copy. A copy packed from another
// shape is ignored, and so is any copy on a CPU without the AVX2 kernel. kernel: kAuto uses
// AVX-512 where the CPU has it (the same operations per output, so the same bits), kAvx2 not.
void dense_forward(const Eigen::MatrixXf& W, const PackedMatrix& W_packed, const float* x,
                   const float* b, float* y, DenseKernel kernel = DenseKernel::kAuto);

}  // namespace fingertrack::detail
