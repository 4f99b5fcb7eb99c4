#pragma once

#include <span>
#include <vector>

namespace intrinsic {

// The median of `values`, reordered in place (std::nth_element). An odd count gives the middle
// value; an even count the mean of the two middle values, 0.5 · (a + b) in the values' own
// type (as Matlab's median). No values give 0.
float median_in_place(std::span<float> values);
double median_in_place(std::span<double> values);
// The same median of floats with the mean of the two middle values taken in double.
double median_in_place_as_double(std::span<float> values);

// The median of a copy of `values` (see median_in_place).
inline double median(std::vector<double> values) { return median_in_place(values); }

// The value of rank floor(q · (n − 1)) (0-based, the product taken in double) among the n
// `values`, reordered in place (std::nth_element); q in [0, 1]. No values give 0.
float percentile_in_place(std::span<float> values, double q);

}  // namespace intrinsic
