#pragma once

#include <array>
#include <vector>

#include "intrinsic/core/image.hpp"

namespace intrinsic::solver {

// The unknowns of the decomposition on one pixel grid, as planes (struct of arrays):
// log-reflectance r (3 planes) and grey log-shading s (1 plane), row-major.
struct LogLayers {
  int width = 0;
  int height = 0;
  std::array<std::vector<float>, 3> r;
  std::vector<float> s;

  LogLayers() = default;
  LogLayers(int width, int height);
  std::size_t size() const { return s.size(); }

  // Bilinear resampling of both layers to width x height (coarse-to-fine initialisation), with
  // pixel edges mapped onto pixel edges as core's resize_bilinear does; into `out`, reusing its
  // storage when it has that size.
  LogLayers resized(int new_width, int new_height) const;
  void resize_into(int new_width, int new_height, LogLayers& out) const;
  // exp(r) as a 3-channel image and exp(s) as a 1-channel image.
  ImageF albedo() const;
  ImageF shading() const;
};

}  // namespace intrinsic::solver
