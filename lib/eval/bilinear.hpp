#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "intrinsic/core/color.hpp"
#include "intrinsic/core/image.hpp"

namespace intrinsic::eval::detail {

// The four neighbours of a sub-pixel position (pixel centres at integer coordinates) and their
// bilinear weights; neighbours beyond the border are clamped onto it. The position must lie
// within the image's pixel area ((-0.5, -0.5) to (width - 0.5, height - 0.5)).
struct BilinearTaps {
  std::array<int, 4> x{};
  std::array<int, 4> y{};
  std::array<float, 4> weight{};

  BilinearTaps(float u, float v, int width, int height) {
    const float fu = std::floor(u), fv = std::floor(v);
    const float a = u - fu, b = v - fv;
    const int x0 = static_cast<int>(fu), y0 = static_cast<int>(fv);
    const int xs[2] = {std::clamp(x0, 0, width - 1), std::clamp(x0 + 1, 0, width - 1)};
    const int ys[2] = {std::clamp(y0, 0, height - 1), std::clamp(y0 + 1, 0, height - 1)};
    const float wx[2] = {1.0f - a, a}, wy[2] = {1.0f - b, b};
    for (int k = 0; k < 4; ++k) {
      x[k] = xs[k & 1];
      y[k] = ys[k >> 1];
      weight[k] = wx[k & 1] * wy[k >> 1];
    }
  }

  // Σ weight·image(x, y, c).
  float sample(const ImageF& image, int c) const {
    return sample(image, c, [](float v) { return v; });
  }
  // Σ weight·safe_log(image(x, y, c)): interpolation in the log domain.
  float sample_log(const ImageF& image, int c) const { return sample(image, c, safe_log); }

 private:
  template <typename F>
  float sample(const ImageF& image, int c, F&& f) const {
    float sum = 0.0f;
    for (int k = 0; k < 4; ++k)
      if (weight[k] != 0.0f) sum += weight[k] * f(image(x[k], y[k], c));
    return sum;
  }
};

}  // namespace intrinsic::eval::detail
