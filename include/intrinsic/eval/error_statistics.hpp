#pragma once

#include <cstddef>
#include <vector>

namespace intrinsic::eval {

// Summary of a set of non-negative errors (absolute log differences, spreads).
struct ErrorStatistics {
  std::size_t count = 0;
  double mean = 0.0;
  double median = 0.0;           // mean of the two middle values when count is even
  double rms = 0.0;              // sqrt(mean of squares)
  double max = 0.0;
  double fraction_within = 0.0;  // share of values <= the tolerance given to summarize()
};

// Statistics of `values` (reordered in place). All fields are 0 when `values` is empty.
ErrorStatistics summarize(std::vector<float>& values, double tolerance);

}  // namespace intrinsic::eval
