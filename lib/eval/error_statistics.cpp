#include "intrinsic/eval/error_statistics.hpp"

#include <algorithm>
#include <cmath>

namespace intrinsic::eval {

ErrorStatistics summarize(std::vector<float>& values, double tolerance) {
  ErrorStatistics s;
  s.count = values.size();
  if (values.empty()) return s;
  double sum = 0.0, sum_sq = 0.0, max = 0.0;
  std::size_t within = 0;
  for (const float v : values) {
    sum += v;
    sum_sq += static_cast<double>(v) * v;
    max = std::max(max, static_cast<double>(v));
    if (v <= tolerance) ++within;
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sum_sq / n);
  s.max = max;
  s.fraction_within = static_cast<double>(within) / n;
  const std::size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half), values.end());
  s.median = values[half];
  if (values.size() % 2 == 0) {
    // The largest value of the lower half.
    const float lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half));
    s.median = 0.5 * (s.median + lower);
  }
  return s;
}

}  // namespace intrinsic::eval
