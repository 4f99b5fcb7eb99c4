#include "intrinsic/solver/log_layers.hpp"

#include <cmath>

#include "intrinsic/core/pyramid.hpp"

namespace intrinsic::solver {

LogLayers::LogLayers(int w, int h) : width(w), height(h) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  for (auto& plane : r) plane.assign(n, 0.0f);
  s.assign(n, 0.0f);
}

LogLayers LogLayers::resized(int new_width, int new_height) const {
  ImageF packed(width, height, 4);
  for (std::size_t k = 0; k < size(); ++k) {
    for (int c = 0; c < 3; ++c) packed.data()[4 * k + c] = r[c][k];
    packed.data()[4 * k + 3] = s[k];
  }
  const ImageF big = resize_bilinear(packed, new_width, new_height);
  LogLayers out(new_width, new_height);
  for (std::size_t k = 0; k < out.size(); ++k) {
    for (int c = 0; c < 3; ++c) out.r[c][k] = big.data()[4 * k + c];
    out.s[k] = big.data()[4 * k + 3];
  }
  return out;
}

ImageF LogLayers::albedo() const {
  ImageF out(width, height, 3);
  for (std::size_t k = 0; k < size(); ++k)
    for (int c = 0; c < 3; ++c) out.data()[3 * k + c] = std::exp(r[c][k]);
  return out;
}

ImageF LogLayers::shading() const {
  ImageF out(width, height, 1);
  for (std::size_t k = 0; k < size(); ++k) out.data()[k] = std::exp(s[k]);
  return out;
}

}  // namespace intrinsic::solver
