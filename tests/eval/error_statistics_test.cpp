#include "intrinsic/eval/error_statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace intrinsic::eval {
namespace {

TEST(ErrorStatistics, EvenCount) {
  std::vector<float> values = {3.0f, 1.0f, 4.0f, 2.0f};
  const ErrorStatistics s = summarize(values, 2.0);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.fraction_within, 0.5);  // 1 and 2
}

TEST(ErrorStatistics, OddCount) {
  std::vector<float> values = {5.0f, 0.0f, 1.0f, 9.0f, 2.0f};
  const ErrorStatistics s = summarize(values, 0.5);
  EXPECT_DOUBLE_EQ(s.median, 2.0);
  EXPECT_DOUBLE_EQ(s.mean, 17.0 / 5.0);
  EXPECT_DOUBLE_EQ(s.fraction_within, 0.2);
}

TEST(ErrorStatistics, EmptyIsAllZero) {
  std::vector<float> values;
  const ErrorStatistics s = summarize(values, 1.0);
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.mean, 0.0);
  EXPECT_EQ(s.median, 0.0);
}

}  // namespace
}  // namespace intrinsic::eval
