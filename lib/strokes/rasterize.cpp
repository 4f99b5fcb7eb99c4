#include "intrinsic/strokes/rasterize.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic::strokes {
namespace {

float distance_to_segment(const Eigen::Vector2f& p, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  const Eigen::Vector2f ab = b - a;
  const float length2 = ab.squaredNorm();
  const float t = length2 > 0.0f ? std::clamp((p - a).dot(ab) / length2, 0.0f, 1.0f) : 0.0f;
  return (p - (a + t * ab)).norm();
}

// Per-pixel weight of one stroke alone.
void rasterize_polyline(const io::Stroke& stroke, ImageF& weight) {
  const float radius = stroke.radius_px;
  const std::size_t segments = stroke.points.size() == 1 ? 1 : stroke.points.size() - 1;
  for (std::size_t k = 0; k < segments && !stroke.points.empty(); ++k) {
    const Eigen::Vector2f a = stroke.points[k];
    const Eigen::Vector2f b = stroke.points[std::min(k + 1, stroke.points.size() - 1)];
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - radius)));
    const int x1 = std::min(weight.width() - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + radius)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - radius)));
    const int y1 = std::min(weight.height() - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + radius)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const float d = distance_to_segment(Eigen::Vector2f(static_cast<float>(x), static_cast<float>(y)), a, b);
        if (d >= radius) continue;
        const float w = 1.0f - (d / radius) * (d / radius);
        weight(x, y) = std::max(weight(x, y), w);
      }
  }
}

void rasterize_pixels(const io::Stroke& stroke, ImageF& weight) {
  ImageU8 inside(weight.width(), weight.height(), 1, 0);
  for (const Eigen::Vector2i& p : stroke.pixels)
    if (inside.contains(p.x(), p.y())) inside(p.x(), p.y()) = 1;
  for (const Eigen::Vector2i& p : stroke.pixels) {
    if (!inside.contains(p.x(), p.y())) continue;
    weight(p.x(), p.y()) = std::max(weight(p.x(), p.y()), region_weight(inside, p.x(), p.y()));
  }
}

}  // namespace

float region_weight(const ImageU8& labels, int x, int y) {
  const std::uint8_t label = labels(x, y);
  const int reach = static_cast<int>(std::ceil(kScribbleFadePx));
  float nearest = kScribbleFadePx;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx) {
      const int u = x + dx, v = y + dy;
      if (labels.contains(u, v) && labels(u, v) == label) continue;
      nearest = std::min(nearest, std::hypot(static_cast<float>(dx), static_cast<float>(dy)));
    }
  return std::min(1.0f, (nearest / kScribbleFadePx) * (nearest / kScribbleFadePx));
}

StrokeMap rasterize(const std::vector<io::Stroke>& strokes, int width, int height, std::optional<int> frame) {
  StrokeMap map(width, height);
  ImageF single(width, height, 1);
  for (const io::Stroke& stroke : strokes) {
    if (frame && stroke.frame && *stroke.frame != *frame) continue;
    if (map.constraints.size() == kMaxStrokes)
      throw InvalidArgument("rasterize: more than " + std::to_string(kMaxStrokes) + " strokes");
    require(stroke.radius_px > 0.0f, "rasterize: stroke radius_px must be > 0");
    single.fill(0.0f);
    rasterize_polyline(stroke, single);
    rasterize_pixels(stroke, single);
    map.constraints.push_back({stroke.type, stroke.color});
    const auto id = static_cast<std::uint8_t>(map.constraints.size());
    // Later strokes win ties, as a later stroke painted over an earlier one.
    for (std::size_t i = 0; i < single.pixel_count(); ++i)
      if (single.data()[i] > 0.0f && single.data()[i] >= map.weight.data()[i]) {
        map.weight.data()[i] = single.data()[i];
        map.id.data()[i] = id;
      }
  }
  return map;
}

}  // namespace intrinsic::strokes
