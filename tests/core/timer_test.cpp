#include "intrinsic/core/timer.hpp"

#include <gtest/gtest.h>

#include <chrono>

namespace intrinsic {
namespace {

TEST(Timer, MeasuresSinceAPointInThePastInEachUnit) {
  const auto start = std::chrono::steady_clock::now() - std::chrono::milliseconds(1500);
  const double seconds = seconds_since(start);
  const double ms = ms_since(start);
  EXPECT_GE(seconds, 1.5);
  EXPECT_LT(seconds, 60.0);
  EXPECT_GE(ms, 1500.0);
  EXPECT_LT(ms, 60000.0);
  EXPECT_GE(ms, 1e3 * seconds);  // measured later
}

}  // namespace
}  // namespace intrinsic
