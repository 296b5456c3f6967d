#pragma once
// y = W x + b for one dense layer, W column-major (rows x cols): the runtime's per-frame hot
// spot. Private to the runtime.
namespace fingertrack::detail {

enum class DenseKernel { kAuto, kPortable, kAvx2 };

// kAuto: the AVX2 + FMA kernel when the CPU has both (checked once), else the portable one.
// kAvx2 on a CPU without it falls back to the portable kernel. No allocation.
void dense_forward(const float* W, int rows, int cols, const float* x, const float* b, float* y,
                   DenseKernel kernel = DenseKernel::kAuto);

// Whether kAuto uses the AVX2 kernel on this machine.
bool dense_avx2_available();

}  // namespace fingertrack::detail
