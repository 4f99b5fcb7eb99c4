#include "intrinsic/core/statistics.hpp"

#include <algorithm>
#include <cstddef>

namespace intrinsic {
namespace {

// R: the type the mean of the two middle values is taken in.
template <typename R, typename T>
R median_of(std::span<T> values) {
  const std::size_t n = values.size();
  if (n == 0) return R(0);
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(values.begin(), middle, values.end());
  if (n % 2 == 1) return R(*middle);
  // The lower middle value is the largest of those before `middle`.
  return R(0.5) * (R(*middle) + R(*std::max_element(values.begin(), middle)));
}

}  // namespace

float median_in_place(std::span<float> values) { return median_of<float>(values); }
double median_in_place(std::span<double> values) { return median_of<double>(values); }
double median_in_place_as_double(std::span<float> values) { return median_of<double>(values); }

float percentile_in_place(std::span<float> values, double q) {
  if (values.empty()) return 0.0f;
  const auto rank = static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + rank, values.end());
  return values[static_cast<std::size_t>(rank)];
}

}  // namespace intrinsic
