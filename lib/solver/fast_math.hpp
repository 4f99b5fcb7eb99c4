#pragma once

#include <bit>
#include <cstdint>

namespace intrinsic::solver::detail {

// log2 and exp2 by polynomials on the float's mantissa, branch-free so that loops over pixels
// vectorise: |fast_log2(x) - log2(x)| < 5e-6 for normal positive x, and fast_exp2 has relative
// error below 2e-7 on (-126, 127). Least-squares fits of degree 6 and 5 on [1, 2) and [0, 1).
inline float fast_log2(float x) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  const float exponent = static_cast<float>(static_cast<std::int32_t>(bits >> 23) - 127);
  const float t = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u) - 1.0f;
  const float poly =
      t * (1.44251703f +
           t * (-0.717898381f + t * (0.456894174f + t * (-0.27736505f + t * (0.121914139f + t * -0.0260663015f)))));
  return exponent + poly;
}

// For y in (-126, 127); no clamping, so that loops over it vectorise (comparisons and selects
// defeat GCC's vectoriser at -O2).
inline float fast_exp2(float y) {
  // floor(y) by truncating a positive number.
  const std::int32_t whole = static_cast<std::int32_t>(y + 128.0f) - 128;
  const float f = y - static_cast<float>(whole);
  const float poly =
      1.0f + f * (0.693152745f + f * (0.240153192f + f * (0.0558281836f + f * (0.00898895461f + f * 0.00187664344f))));
  return std::bit_cast<float>(static_cast<std::uint32_t>(whole + 127) << 23) * poly;
}

// x^k for x > 0 with k log2(x) in (-126, 127).
inline float fast_pow(float x, float k) { return fast_exp2(k * fast_log2(x)); }

// The IRLS weight of eq. 6's smoothed p-norm, d/dt (t + delta^2)^(p/2), at a squared
// difference t (for the options' ranges, (p/2 - 1) log2(t + delta^2) stays far inside the
// domain of fast_exp2).
inline float irls_weight(float t, float p, float delta2) { return 0.5f * p * fast_pow(t + delta2, 0.5f * p - 1.0f); }

}  // namespace intrinsic::solver::detail
