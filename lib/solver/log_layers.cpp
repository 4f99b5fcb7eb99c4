#include "intrinsic/solver/log_layers.hpp"

#include <cmath>

#include <algorithm>

namespace intrinsic::solver {

LogLayers::LogLayers(int w, int h) : width(w), height(h) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  for (auto& plane : r) plane.assign(n, 0.0f);
  s.assign(n, 0.0f);
}

LogLayers LogLayers::resized(int new_width, int new_height) const {
  LogLayers out;
  resize_into(new_width, new_height, out);
  return out;
}

void LogLayers::resize_into(int new_width, int new_height, LogLayers& out) const {
  if (out.width != new_width || out.height != new_height) out = LogLayers(new_width, new_height);
  const float sx = static_cast<float>(width) / static_cast<float>(new_width);
  const float sy = static_cast<float>(height) / static_cast<float>(new_height);
  for (int y = 0; y < new_height; ++y) {
    const float fy = std::clamp((static_cast<float>(y) + 0.5f) * sy - 0.5f, 0.0f, static_cast<float>(height - 1));
    const int y0 = static_cast<int>(fy), y1 = std::min(y0 + 1, height - 1);
    const float ty = fy - static_cast<float>(y0);
    for (int x = 0; x < new_width; ++x) {
      const float fx = std::clamp((static_cast<float>(x) + 0.5f) * sx - 0.5f, 0.0f, static_cast<float>(width - 1));
      const int x0 = static_cast<int>(fx), x1 = std::min(x0 + 1, width - 1);
      const float tx = fx - static_cast<float>(x0);
      const std::size_t a = static_cast<std::size_t>(y0) * width + x0, b = static_cast<std::size_t>(y0) * width + x1;
      const std::size_t c = static_cast<std::size_t>(y1) * width + x0, d = static_cast<std::size_t>(y1) * width + x1;
      const std::size_t k = static_cast<std::size_t>(y) * new_width + x;
      auto blend = [&](const std::vector<float>& v) {
        return (1 - ty) * ((1 - tx) * v[a] + tx * v[b]) + ty * ((1 - tx) * v[c] + tx * v[d]);
      };
      for (int ch = 0; ch < 3; ++ch) out.r[ch][k] = blend(r[ch]);
      out.s[k] = blend(s);
    }
  }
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
