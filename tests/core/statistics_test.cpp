#include "intrinsic/core/statistics.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace intrinsic {
namespace {

TEST(Median, OddCountGivesTheMiddleValue) {
  EXPECT_EQ(median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(median({5.0}), 5.0);
}

TEST(Median, EvenCountGivesTheMeanOfTheTwoMiddleValues) {
  EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_EQ(median({2.0, 1.0}), 1.5);
}

TEST(Median, NoValuesGiveZero) { EXPECT_EQ(median({}), 0.0); }

TEST(Median, InPlaceWorksOnFloatsAndReordersThem) {
  std::vector<float> values = {4.0f, 1.0f, 3.0f, 2.0f};
  EXPECT_EQ(median_in_place(std::span<float>(values)), 2.5f);
  EXPECT_EQ(values.size(), 4u);
}

TEST(Median, TheMeanIsTakenInTheChosenType) {
  // 1 and 1 + 2^-23 are neighbouring floats: their mean 1 + 2^-24 is a double but no float (in
  // float, 2 + 2^-23 rounds to 2).
  const float next = 1.0f + 0x1.0p-23f;
  std::vector<float> a = {next, 1.0f};
  EXPECT_EQ(median_in_place(std::span<float>(a)), 1.0f);
  std::vector<float> b = {next, 1.0f};
  EXPECT_EQ(median_in_place_as_double(b), 1.0 + 0x1.0p-24);
}

TEST(Percentile, TakesTheValueOfRankFloorQTimesNMinusOne) {
  std::vector<float> values = {7, 3, 10, 0, 5, 1, 9, 2, 8, 4, 6};  // 0..10
  EXPECT_EQ(percentile_in_place(values, 0.99), 9.0f);  // rank floor(9.9) = 9
  EXPECT_EQ(percentile_in_place(values, 0.5), 5.0f);
  EXPECT_EQ(percentile_in_place(values, 1.0), 10.0f);
  EXPECT_EQ(percentile_in_place(values, 0.0), 0.0f);
}

TEST(Percentile, NoValuesGiveZero) {
  std::vector<float> none;
  EXPECT_EQ(percentile_in_place(none, 0.99), 0.0f);
}

}  // namespace
}  // namespace intrinsic
