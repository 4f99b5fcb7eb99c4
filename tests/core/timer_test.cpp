#include "intrinsic/core/timer.hpp"

#include <gtest/gtest.h>

#include <chrono>

namespace intrinsic {
namespace {

TEST(Timer, MeasuresSecondsSinceAPointInThePast) {
  const auto start = std::chrono::steady_clock::now() - std::chrono::milliseconds(1500);
  const double seconds = seconds_since(start);
  EXPECT_GE(seconds, 1.5);
  EXPECT_LT(seconds, 60.0);
}

}  // namespace
}  // namespace intrinsic
