#include "intrinsic/core/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace intrinsic {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  for (int threads : {1, 2, 4}) {
    ScopedThreadCount scope(threads);
    std::vector<std::atomic<int>> hits(1001);
    parallel_for(1001, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) ++hits[i];
    });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
}

TEST(ParallelFor, EmptyRangeCallsNothing) {
  bool called = false;
  parallel_for(0, [&](std::int64_t, std::int64_t) { called = true; });
  EXPECT_FALSE(called);
}

TEST(ParallelFor, RethrowsTheBodysException) {
  ScopedThreadCount scope(2);
  EXPECT_THROW(parallel_for(100, [](std::int64_t begin, std::int64_t) {
                 if (begin == 50) throw std::runtime_error("boom");
               }, 10),
               std::runtime_error);
}

TEST(ParallelReduce, IsBitIdenticalAcrossThreadCounts) {
  std::vector<float> values(100003);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = 1.0f / (1.0f + i % 977);
  auto sum_with = [&](int threads) {
    ScopedThreadCount scope(threads);
    return parallel_reduce(
        static_cast<std::int64_t>(values.size()), 0.0f,
        [&](std::int64_t begin, std::int64_t end) {
          float s = 0.0f;
          for (std::int64_t i = begin; i < end; ++i) s += values[i];
          return s;
        },
        [](float a, float b) { return a + b; });
  };
  const float one = sum_with(1);
  EXPECT_EQ(one, sum_with(2));
  EXPECT_EQ(one, sum_with(3));
  const double exact = std::accumulate(values.begin(), values.end(), 0.0);
  EXPECT_NEAR(one, exact, 1e-3);
}

TEST(ThreadCount, ScopeRestores) {
  set_thread_count(0);
  const int all = thread_count();
  {
    ScopedThreadCount scope(1);
    EXPECT_EQ(thread_count(), 1);
  }
  EXPECT_EQ(thread_count(), all);
  EXPECT_GE(all, 1);
}

}  // namespace
}  // namespace intrinsic
