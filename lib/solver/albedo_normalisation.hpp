#pragma once

#include <algorithm>
#include <cstddef>
#include <span>

namespace intrinsic::solver::detail {

// The albedo normalisation (IntrinsicOptions::normalize_percentile, RetinexOptions): the value
// of rank floor(percentile · (n − 1)) (0-based, the product taken in float) among the n solved
// pixels' maximum log-albedo channels in `max_log`, which is reordered (std::nth_element).
// Adding minus this value to log-albedo (and this value to log-shading) puts that percentile's
// brightest channel at 1. `max_log` must not be empty.
inline float albedo_percentile_log(std::span<float> max_log, float percentile) {
  const auto nth = static_cast<std::size_t>(percentile * static_cast<float>(max_log.size() - 1));
  std::nth_element(max_log.begin(), max_log.begin() + static_cast<std::ptrdiff_t>(nth), max_log.end());
  return max_log[nth];
}

}  // namespace intrinsic::solver::detail
