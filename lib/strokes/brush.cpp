#include "intrinsic/strokes/brush.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "chunked.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/timer.hpp"

namespace intrinsic::strokes {
namespace {

// A point of the stroke on the view with the brush radius there (pixels).
struct BrushSample {
  Eigen::Vector2f pixel;
  float radius_px;
};

// The polyline every half pixel (its ends included), then the explicit pixels.
std::vector<BrushSample> brush_samples(const io::Stroke& stroke) {
  std::vector<BrushSample> samples;
  const std::vector<Eigen::Vector2f>& points = stroke.points;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const Eigen::Vector2f a = points[k], b = points[k + 1];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.5f)));
    for (int s = 0; s < steps; ++s)
      samples.push_back({a + (static_cast<float>(s) / static_cast<float>(steps)) * (b - a), stroke.radius_px});
  }
  if (!points.empty()) samples.push_back({points.back(), stroke.radius_px});
  for (const Eigen::Vector2i& p : stroke.pixels) samples.push_back({p.cast<float>(), 0.5f});
  return samples;
}

}  // namespace

std::string BrushSummary::brief() const {
  char text[160];
  std::snprintf(text, sizeof text, "%lld samples on the surface (%lld missed), %lld voxels, %.1f ms",
                static_cast<long long>(surface_points), static_cast<long long>(missed_points),
                static_cast<long long>(voxels), 1000.0 * seconds);
  return text;
}

BrushSummary paint_stroke(volume::TsdfVolume& volume, const io::Stroke& stroke, std::uint8_t id,
                          const ImageF& view_depth, const PinholeCamera& camera, const Rigid3f& world_from_camera) {
  require(volume.has_attributes(), "paint_stroke: the volume stores no attributes (VolumeOptions.attributes)");
  require(id >= 1, "paint_stroke: stroke id must be >= 1");
  camera.validate();
  require(view_depth.channels() == 1 && view_depth.same_size(camera.width, camera.height),
          "paint_stroke: view_depth must be a 1-channel image of the camera's size");
  require(std::isfinite(stroke.radius_px) && stroke.radius_px > 0.0f, "paint_stroke: stroke radius_px must be > 0");
  const auto start = detail::Clock::now();
  BrushSummary summary;
  const std::vector<BrushSample> samples = brush_samples(stroke);

  const volume::TsdfVolume& grid = volume;
  const float voxel = grid.voxel_size();
  const float band = grid.options().attribute_band_voxels * voxel;
  const float truncation = grid.options().truncation;
  // Observed and within the attribute band: where ray casts and meshes read stroke ids from.
  auto surface_voxel = [&](const Eigen::Vector3i& v) -> std::int64_t {
    const std::int64_t i = grid.find_voxel(v);
    if (i < 0 || grid.weight(i) == 0 || std::abs(grid.tsdf(i)) * truncation >= band) return -1;
    return i;
  };

  struct Hits {
    std::int64_t surface = 0, missed = 0;
  };
  std::vector<Hits> hits(samples.size());
  std::vector<std::int64_t> marked = detail::gather<std::int64_t>(
      static_cast<std::int64_t>(samples.size()), 1,
      [&](std::int64_t begin, std::int64_t end, std::vector<std::int64_t>& out) {
        for (std::int64_t k = begin; k < end; ++k) {
          const BrushSample& sample = samples[static_cast<std::size_t>(k)];
          const int u = static_cast<int>(std::lround(sample.pixel.x())), v = static_cast<int>(std::lround(sample.pixel.y()));
          const float z = view_depth.contains(u, v) ? view_depth(u, v) : 0.0f;
          if (!(std::isfinite(z) && z > 0.0f)) {
            ++hits[static_cast<std::size_t>(k)].missed;
            continue;
          }
          ++hits[static_cast<std::size_t>(k)].surface;
          const Eigen::Vector3f centre = world_from_camera * camera.unproject(sample.pixel, z);
          const float radius = sample.radius_px * z / camera.fx;
          if (const std::int64_t i = surface_voxel(grid.voxel_containing(centre)); i >= 0) out.push_back(i);
          // Voxels whose centre (v + 0.5) * voxel lies within the sphere.
          const Eigen::Vector3f q = centre / voxel;
          const float r = radius / voxel;
          Eigen::Vector3i lo, hi;
          for (int a = 0; a < 3; ++a) {
            lo[a] = static_cast<int>(std::ceil(q[a] - r - 0.5f));
            hi[a] = static_cast<int>(std::floor(q[a] + r - 0.5f));
          }
          for (int x = lo.x(); x <= hi.x(); ++x)
            for (int y = lo.y(); y <= hi.y(); ++y)
              for (int zz = lo.z(); zz <= hi.z(); ++zz) {
                const Eigen::Vector3i c(x, y, zz);
                if ((c.cast<float>().array() + 0.5f - q.array()).matrix().squaredNorm() > r * r) continue;
                if (const std::int64_t i = surface_voxel(c); i >= 0) out.push_back(i);
              }
        }
      });
  for (const Hits& h : hits) {
    summary.surface_points += h.surface;
    summary.missed_points += h.missed;
  }
  std::sort(marked.begin(), marked.end());
  marked.erase(std::unique(marked.begin(), marked.end()), marked.end());
  std::uint8_t* ids = volume.arrays().stroke_id;
  for (const std::int64_t i : marked) ids[i] = id;
  summary.voxels = static_cast<std::int64_t>(marked.size());
  summary.seconds = seconds_since(start);
  return summary;
}

}  // namespace intrinsic::strokes
