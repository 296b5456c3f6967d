// Seeds and hashes feed data (simulated sessions, occlusion masks, training order, dataset
// build keys): these values were computed from the code each helper replaced (sim's
// mix_seed / derive_seed, learn's derive_seed, occlusion's and the stream sender's
// splitmix64, dataset's text_hash) before it was moved here, so a change shows.
#include "fingertrack/core/hash.h"

#include <gtest/gtest.h>

#include <string>

namespace fingertrack::core {
namespace {

TEST(Hash, DeriveSeedIsTheTrainingStreamSeed) {
  EXPECT_EQ(derive_seed(0, 0), 0xe220a8397b1dcdafull);
  EXPECT_EQ(derive_seed(0, 1), 0x6e789e6aa1b965f4ull);
  EXPECT_EQ(derive_seed(1, 7), 0x85e7bb0f12278575ull);
  EXPECT_EQ(derive_seed(42, 1), 0x28efe333b266f103ull);
  EXPECT_EQ(derive_seed(3735928559ull, 7), 0xb30a4ccf430b1b5aull);
}

TEST(Hash, MixSeedsIsTheSimulatorStreamSeed) {
  EXPECT_EQ(mix_seeds(0, 0), 0xf2253e3606a0bf0full);
  EXPECT_EQ(mix_seeds(0, 1), 0xfa3ffa3f3d9820e6ull);
  EXPECT_EQ(mix_seeds(1, 0), 0x3ed106de753c4c92ull);
  EXPECT_EQ(mix_seeds(42, 7), 0x259395266a79a30cull);
  EXPECT_EQ(mix_seeds(3735928559ull, 1), 0xaa13abfe57ff91afull);
  EXPECT_EQ(mix_seed(0), 0xe220a8397b1dcdafull);
  EXPECT_EQ(mix_seed(1), 0x910a2dec89025cc1ull);
  EXPECT_EQ(mix_seed(42), 0xbdd732262feb6e95ull);
}

TEST(Hash, Splitmix64StepsMatchTheCountedOutputs) {
  uint64_t s = 42;
  EXPECT_EQ(splitmix64(s), 0xbdd732262feb6e95ull);
  EXPECT_EQ(splitmix64(s), 0x28efe333b266f103ull);
  EXPECT_EQ(splitmix64(s), 0x47526757130f9f52ull);
  EXPECT_EQ(derive_seed(42, 2), 0x47526757130f9f52ull);
  uint64_t u = 42;
  EXPECT_EQ(splitmix64_uniform(u), 0.74156487877182331);
  EXPECT_EQ(splitmix64_uniform(u), 0.1599103928769201);
  EXPECT_EQ(splitmix64_uniform(u), 0.27860113025513866);
}

TEST(Hash, Fnv1aKnownValues) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);  // the published FNV-1a test vector
  EXPECT_EQ(fnv1a64("S1"), 0x0945ff07b5d5a329ull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
  // Continuing a hash equals hashing the concatenation.
  EXPECT_EQ(fnv1a64("bar", fnv1a64("foo")), fnv1a64("foobar"));
  const std::string s = "foobar";
  EXPECT_EQ(fnv1a64_bytes(s.data(), s.size()), fnv1a64(s));
}

}  // namespace
}  // namespace fingertrack::core
