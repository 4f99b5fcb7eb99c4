#include "intrinsic/core/random.hpp"

#include <gtest/gtest.h>

namespace intrinsic {
namespace {

TEST(SplitMix64, FirstOutputsFromSeedZero) {
  // The reference sequence of Vigna's splitmix64.c from state 0.
  SplitMix64 rng(0);
  EXPECT_EQ(rng.next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(rng.next(), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(rng.next(), 0x06C45D188009454Full);
}

TEST(SplitMix64, PureStepEqualsTheGeneratorsFirstOutput) {
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(splitmix64(1), 0x910A2DEC89025CC1ull);
  EXPECT_EQ(splitmix64(1), SplitMix64(1).next());
  static_assert(splitmix64(0) == 0xE220A8397B1DCDAFull);  // usable in constant expressions
}

TEST(SplitMix64, Finaliser) {
  EXPECT_EQ(splitmix64_finalise(0), 0u);
  EXPECT_EQ(splitmix64_finalise(1), 0x5692161D100B05E5ull);
  EXPECT_EQ(splitmix64_finalise(kSplitMix64Increment), 0xE220A8397B1DCDAFull);
}

TEST(SplitMix64, UniformIsTheTop53BitsScaledToTheUnitInterval) {
  EXPECT_EQ(to_unit(0), 0.0);
  EXPECT_EQ(to_unit(~0ull), 1.0 - 0x1.0p-53);
  EXPECT_EQ(to_unit(1ull << 63), 0.5);
  SplitMix64 rng(0);
  EXPECT_EQ(rng.uniform(), to_unit(0xE220A8397B1DCDAFull));
}

}  // namespace
}  // namespace intrinsic
