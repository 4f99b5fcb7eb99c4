#pragma once

#include <vector>

#include "intrinsic/core/image.hpp"

namespace intrinsic {

enum class PyramidFilter {
  kBox,       // 2x2 mean
  kGaussian,  // separable binomial [1 4 6 4 1]/16, then every second pixel
};

// Half-size image (dimensions rounded down). Pixel (x, y) of the result covers pixels
// (2x..2x+1, 2y..2y+1) of the input.
ImageF downsample(const ImageF& image, PyramidFilter filter);
// The same into `out`, reusing its storage (for per-frame pyramids).
void downsample(const ImageF& image, PyramidFilter filter, ImageF& out);

// Levels 0 (the input) to levels-1, each half the previous. Stops early when a side would
// drop below `min_side` pixels.
std::vector<ImageF> build_pyramid(const ImageF& image, int levels, PyramidFilter filter,
                                  int min_side = 4);

// Bilinear resampling to width x height with pixel edges mapped onto pixel edges; the
// inverse of `downsample` for coarse-to-fine schemes.
ImageF resize_bilinear(const ImageF& image, int width, int height);

// Area-averaging resampling to a smaller size (each output pixel is the mean of the input
// area it covers); falls back to bilinear where a side grows.
ImageF resize_area(const ImageF& image, int width, int height);

}  // namespace intrinsic
