#include "intrinsic/strokes/stroke_map.hpp"

#include <array>

namespace intrinsic::strokes {

StrokeMap::StrokeMap(int width, int height) : id(width, height, 1, 0), weight(width, height, 1, 0.0f) {}

std::vector<std::size_t> StrokeMap::pixel_counts() const {
  std::vector<std::size_t> counts(constraints.size(), 0);
  for (std::size_t i = 0; i < id.pixel_count(); ++i)
    if (id.data()[i] > 0 && weight.data()[i] > 0.0f) ++counts[id.data()[i] - 1];
  return counts;
}

StrokeMap downsample(const StrokeMap& map) {
  StrokeMap out(map.width() / 2, map.height() / 2);
  out.constraints = map.constraints;
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      // At most four distinct ids among the children.
      std::array<std::uint8_t, 4> ids{};
      std::array<float, 4> sums{};
      int distinct = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const std::uint8_t k = map.id(2 * x + dx, 2 * y + dy);
          if (k == 0) continue;
          int slot = 0;
          while (slot < distinct && ids[slot] != k) ++slot;
          if (slot == distinct) ids[distinct++] = k;
          sums[slot] += map.weight(2 * x + dx, 2 * y + dy);
        }
      int best = -1;
      for (int slot = 0; slot < distinct; ++slot)
        if (best < 0 || sums[slot] > sums[best]) best = slot;
      if (best >= 0 && sums[best] > 0.0f) {
        out.id(x, y) = ids[best];
        out.weight(x, y) = 0.25f * sums[best];
      }
    }
  return out;
}

}  // namespace intrinsic::strokes
