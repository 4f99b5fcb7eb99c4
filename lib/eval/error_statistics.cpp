#include "intrinsic/eval/error_statistics.hpp"

#include <algorithm>
#include <cmath>

#include "intrinsic/core/statistics.hpp"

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
  s.median = median_in_place_as_double(values);
  return s;
}

}  // namespace intrinsic::eval
