#include "intrinsic/core/pyramid.hpp"

#include <algorithm>
#include <cmath>

namespace intrinsic {
namespace {

void box_downsample(const ImageF& in, ImageF& out) {
  const int w = in.width() / 2, h = in.height() / 2, n = in.channels();
  out.reshape(w, h, n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < n; ++c)
        out(x, y, c) = 0.25f * (in(2 * x, 2 * y, c) + in(2 * x + 1, 2 * y, c) +
                                in(2 * x, 2 * y + 1, c) + in(2 * x + 1, 2 * y + 1, c));
}

// Binomial blur along one axis with mirrored borders.
ImageF blur_axis(const ImageF& in, bool horizontal) {
  static constexpr float kTaps[5] = {1.0f / 16, 4.0f / 16, 6.0f / 16, 4.0f / 16, 1.0f / 16};
  const int w = in.width(), h = in.height(), n = in.channels();
  const int extent = horizontal ? w : h;
  auto mirror = [extent](int i) {
    if (extent == 1) return 0;
    while (i < 0 || i >= extent) i = i < 0 ? -i : 2 * extent - 2 - i;
    return i;
  };
  ImageF out(w, h, n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < n; ++c) {
        float sum = 0.0f;
        for (int k = -2; k <= 2; ++k) {
          const int i = mirror((horizontal ? x : y) + k);
          sum += kTaps[k + 2] * (horizontal ? in(i, y, c) : in(x, i, c));
        }
        out(x, y, c) = sum;
      }
  return out;
}

void gaussian_downsample(const ImageF& in, ImageF& out) {
  const ImageF blurred = blur_axis(blur_axis(in, true), false);
  const int w = in.width() / 2, h = in.height() / 2, n = in.channels();
  out.reshape(w, h, n);
  // Sample between the two fine pixels a coarse pixel covers, so the grid stays aligned
  // with the box filter and the pixel-edge convention of PinholeCamera::resized.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < n; ++c)
        out(x, y, c) = 0.25f * (blurred(2 * x, 2 * y, c) + blurred(2 * x + 1, 2 * y, c) +
                                blurred(2 * x, 2 * y + 1, c) + blurred(2 * x + 1, 2 * y + 1, c));
}

}  // namespace

ImageF downsample(const ImageF& image, PyramidFilter filter) {
  ImageF out;
  downsample(image, filter, out);
  return out;
}

void downsample(const ImageF& image, PyramidFilter filter, ImageF& out) {
  require(image.width() >= 2 && image.height() >= 2, "downsample: image smaller than 2x2");
  require(&image != &out, "downsample: the output must not be the input");
  if (filter == PyramidFilter::kBox) {
    box_downsample(image, out);
  } else {
    gaussian_downsample(image, out);
  }
}

std::vector<ImageF> build_pyramid(const ImageF& image, int levels, PyramidFilter filter, int min_side) {
  require(levels >= 1, "build_pyramid: levels must be >= 1");
  std::vector<ImageF> pyramid{image};
  while (static_cast<int>(pyramid.size()) < levels) {
    const ImageF& last = pyramid.back();
    if (last.width() / 2 < min_side || last.height() / 2 < min_side) break;
    pyramid.push_back(downsample(last, filter));
  }
  return pyramid;
}

ImageF resize_bilinear(const ImageF& in, int width, int height) {
  require(width > 0 && height > 0 && !in.empty(), "resize_bilinear: empty size");
  const int n = in.channels();
  ImageF out(width, height, n);
  const float sx = static_cast<float>(in.width()) / width;
  const float sy = static_cast<float>(in.height()) / height;
  for (int y = 0; y < height; ++y) {
    const float fy = std::clamp((y + 0.5f) * sy - 0.5f, 0.0f, static_cast<float>(in.height() - 1));
    const int y0 = static_cast<int>(fy);
    const int y1 = std::min(y0 + 1, in.height() - 1);
    const float ty = fy - y0;
    for (int x = 0; x < width; ++x) {
      const float fx = std::clamp((x + 0.5f) * sx - 0.5f, 0.0f, static_cast<float>(in.width() - 1));
      const int x0 = static_cast<int>(fx);
      const int x1 = std::min(x0 + 1, in.width() - 1);
      const float tx = fx - x0;
      for (int c = 0; c < n; ++c) {
        const float top = (1 - tx) * in(x0, y0, c) + tx * in(x1, y0, c);
        const float bottom = (1 - tx) * in(x0, y1, c) + tx * in(x1, y1, c);
        out(x, y, c) = (1 - ty) * top + ty * bottom;
      }
    }
  }
  return out;
}

namespace {

// Area resampling along one axis: output cell i covers input [i*s, (i+1)*s).
ImageF area_axis(const ImageF& in, int new_extent, bool horizontal) {
  const int old_extent = horizontal ? in.width() : in.height();
  const int w = horizontal ? new_extent : in.width();
  const int h = horizontal ? in.height() : new_extent;
  const int n = in.channels();
  const double scale = static_cast<double>(old_extent) / new_extent;
  ImageF out(w, h, n);
  for (int i = 0; i < new_extent; ++i) {
    const double begin = i * scale, end = (i + 1) * scale;
    const int first = static_cast<int>(std::floor(begin));
    const int last = std::min(old_extent - 1, static_cast<int>(std::ceil(end)) - 1);
    const int other = horizontal ? h : w;
    for (int j = 0; j < other; ++j)
      for (int c = 0; c < n; ++c) {
        double sum = 0.0;
        for (int k = first; k <= last; ++k) {
          const double weight = std::min<double>(k + 1, end) - std::max<double>(k, begin);
          sum += weight * (horizontal ? in(k, j, c) : in(j, k, c));
        }
        (horizontal ? out(i, j, c) : out(j, i, c)) = static_cast<float>(sum / scale);
      }
  }
  return out;
}

}  // namespace

ImageF resize_area(const ImageF& in, int width, int height) {
  require(width > 0 && height > 0 && !in.empty(), "resize_area: empty size");
  if (width > in.width() || height > in.height()) return resize_bilinear(in, width, height);
  ImageF out = width == in.width() ? in : area_axis(in, width, true);
  return height == in.height() ? out : area_axis(out, height, false);
}

}  // namespace intrinsic
