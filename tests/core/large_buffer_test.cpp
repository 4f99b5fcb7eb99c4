#include "intrinsic/core/large_buffer.hpp"

#include <cstdint>
#include <numeric>

#include <gtest/gtest.h>

namespace intrinsic {
namespace {

TEST(LargeVector, HoldsAndGrowsLikeAVector) {
  // 24 MB: mapped apart, on a huge-page boundary (Linux); then grown past its capacity.
  LargeVector<double> values(3'000'000);
  std::iota(values.begin(), values.end(), 0.0);
#if defined(__linux__)
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(values.data()) % (std::uintptr_t{2} << 20), 0u);
#endif
  values.resize(5'000'001, -1.0);
  EXPECT_EQ(values[2'999'999], 2'999'999.0);
  EXPECT_EQ(values.back(), -1.0);
  const LargeVector<double> copy = values;
  EXPECT_EQ(copy, values);

  LargeVector<int> small(10, 7);  // from operator new
  small.push_back(8);
  EXPECT_EQ(std::accumulate(small.begin(), small.end(), 0), 78);
}

}  // namespace
}  // namespace intrinsic
