#pragma once
// Seeds and hashes that feed data (simulated sessions, masks, training order, build keys):
// the same values on every platform and run, so changing any of these changes outputs.
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace fingertrack::core {

// splitmix64 (Steele, Lea & Flood 2014): a 64-bit state advanced by a constant, each
// output the state through a bijective mixer.
constexpr uint64_t kSplitmix64Gamma = 0x9E3779B97F4A7C15ull;
constexpr uint64_t splitmix64_mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
// One generator step: advances `state`, returns the next output.
inline uint64_t splitmix64(uint64_t& state) { return splitmix64_mix(state += kSplitmix64Gamma); }
// Uniform in [0, 1) with 53 bits from one step.
inline double splitmix64_uniform(uint64_t& state) {
  return double(splitmix64(state) >> 11) * (1.0 / 9007199254740992.0);
}

// Output number `tag` (0-based) of splitmix64 started at `seed`: independent streams
// from one seed, one per tag.
constexpr uint64_t derive_seed(uint64_t seed, uint64_t tag) {
  return splitmix64_mix(seed + kSplitmix64Gamma * (tag + 1));
}
// The first splitmix64 output from x: a well-spread seed from any value.
constexpr uint64_t mix_seed(uint64_t x) { return derive_seed(x, 0); }
// A seed from two values, each mixed before they are combined, so that neighbouring seeds
// and streams (session i, stream k) give unrelated results. The simulator's sub-streams.
constexpr uint64_t mix_seeds(uint64_t seed, uint64_t stream) {
  return mix_seed(mix_seed(seed) ^ mix_seed(stream + 0x632BE59BD9B4E019ull));
}

// 64-bit FNV-1a; `h` continues an earlier hash.
constexpr uint64_t kFnv1aOffset = 14695981039346656037ull;
constexpr uint64_t kFnv1aPrime = 1099511628211ull;
inline uint64_t fnv1a64_bytes(const void* data, size_t n, uint64_t h = kFnv1aOffset) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * kFnv1aPrime;
  return h;
}
inline uint64_t fnv1a64(std::string_view s, uint64_t h = kFnv1aOffset) {
  return fnv1a64_bytes(s.data(), s.size(), h);
}

}  // namespace fingertrack::core
