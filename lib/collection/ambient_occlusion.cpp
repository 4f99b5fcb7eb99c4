#include "intrinsic/collection/ambient_occlusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "intrinsic/collection/point_normals.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "random.hpp"

namespace intrinsic::collection {

void AmbientOcclusionOptions::validate() const {
  require(rays >= 1, "AmbientOcclusionOptions.rays must be >= 1");
  require(disc_neighbour >= 1, "AmbientOcclusionOptions.disc_neighbour must be >= 1");
  require(grid_resolution >= 8, "AmbientOcclusionOptions.grid_resolution must be >= 8");
  require(start_offset > 0.0, "AmbientOcclusionOptions.start_offset must be > 0");
}

namespace {

// A disc wider than this many voxels is clipped: it keeps the splatting cost bounded where the
// points are very sparse.
constexpr double kMaxDiscVoxels = 8.0;

struct Occupancy {
  Eigen::Vector3d origin;
  double voxel = 1.0;
  Eigen::Vector3i size;
  std::vector<std::uint8_t> occupied;

  bool inside(const Eigen::Vector3i& v) const { return (v.array() >= 0).all() && (v.array() < size.array()).all(); }
  std::size_t index(const Eigen::Vector3i& v) const {
    return (static_cast<std::size_t>(v.z()) * size.y() + v.y()) * size.x() + v.x();
  }
  Eigen::Vector3i voxel_of(const Eigen::Vector3d& p) const {
    return ((p - origin) / voxel).array().floor().cast<int>();
  }
};

// Any unit vectors t1, t2 completing n to an orthonormal frame.
void tangent_frame(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  t1 = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
  t2 = n.cross(t1);
}

// 3D DDA (Amanatides and Woo 1987) from `start` along `direction` until the ray leaves the grid.
bool blocked(const Occupancy& grid, const Eigen::Vector3d& start, const Eigen::Vector3d& direction) {
  Eigen::Vector3i v = grid.voxel_of(start);
  if (!grid.inside(v)) return false;
  Eigen::Vector3i step;
  Eigen::Vector3d next, delta;
  for (int a = 0; a < 3; ++a) {
    const double d = direction[a];
    step[a] = d > 0 ? 1 : (d < 0 ? -1 : 0);
    const double boundary = grid.origin[a] + (v[a] + (d > 0 ? 1 : 0)) * grid.voxel;
    next[a] = d != 0 ? (boundary - start[a]) / d : std::numeric_limits<double>::infinity();
    delta[a] = d != 0 ? grid.voxel / std::abs(d) : std::numeric_limits<double>::infinity();
  }
  while (grid.inside(v)) {
    if (grid.occupied[grid.index(v)]) return true;
    int a = 0;
    if (next[1] < next[a]) a = 1;
    if (next[2] < next[a]) a = 2;
    v[a] += step[a];
    next[a] += delta[a];
  }
  return false;
}

}  // namespace

std::vector<float> ambient_occlusion(std::span<const Eigen::Vector3f> positions,
                                     std::span<const Eigen::Vector3f> normals, const AmbientOcclusionOptions& options) {
  options.validate();
  require(positions.size() == normals.size(), "ambient_occlusion: positions and normals differ in size");
  const std::size_t n = positions.size();
  if (n == 0) return {};

  const std::vector<Eigen::Vector3f> points(positions.begin(), positions.end());
  const std::vector<std::vector<int>> neighbours = nearest_neighbours(points, options.disc_neighbour + 1);
  Eigen::Vector3d lo = points[0].cast<double>(), hi = lo;
  for (const auto& p : points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  Occupancy grid;
  grid.voxel = std::max((hi - lo).maxCoeff(), 1e-9) / options.grid_resolution;
  grid.origin = lo.array() - 2.0 * grid.voxel;
  grid.size = (((hi - lo).array() / grid.voxel).ceil() + 4.0).cast<int>();
  grid.occupied.assign(static_cast<std::size_t>(grid.size.prod()), 0);

  // Splat each point as a disc in its tangent plane (serial: voxels are shared).
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = points[i].cast<double>();
    const double radius =
        std::min(kMaxDiscVoxels * grid.voxel, (points[neighbours[i].back()].cast<double>() - p).norm());
    Eigen::Vector3d t1, t2;
    tangent_frame(normals[i].cast<double>().normalized(), t1, t2);
    const double spacing = 0.5 * grid.voxel;
    for (double u = -radius; u <= radius; u += spacing)
      for (double w = -radius; w <= radius; w += spacing) {
        if (u * u + w * w > radius * radius) continue;
        const Eigen::Vector3i v = grid.voxel_of(p + u * t1 + w * t2);
        if (grid.inside(v)) grid.occupied[grid.index(v)] = 1;
      }
    const Eigen::Vector3i v = grid.voxel_of(p);
    if (grid.inside(v)) grid.occupied[grid.index(v)] = 1;
  }

  const int strata = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(options.rays)))));
  std::vector<float> alpha(n, 1.0f);
  parallel_for(static_cast<std::int64_t>(n), [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t i = first; i < last; ++i) {
      SplitMix64 rng(detail::stream_seed(options.seed, static_cast<std::uint64_t>(i)));
      const Eigen::Vector3d normal = normals[i].cast<double>().normalized();
      Eigen::Vector3d t1, t2;
      tangent_frame(normal, t1, t2);
      const Eigen::Vector3d start = points[i].cast<double>() + options.start_offset * grid.voxel * normal;
      int open = 0;
      for (int r = 0; r < options.rays; ++r) {
        // Cosine-weighted directions, stratified over (u1, u2) when rays is a square.
        const int s = r % (strata * strata);
        const double u1 = (s / strata + rng.uniform()) / strata;
        const double u2 = (s % strata + rng.uniform()) / strata;
        const double radius = std::sqrt(u1), phi = 2.0 * std::numbers::pi * u2;
        const Eigen::Vector3d direction =
            radius * std::cos(phi) * t1 + radius * std::sin(phi) * t2 + std::sqrt(std::max(0.0, 1.0 - u1)) * normal;
        if (!blocked(grid, start, direction)) ++open;
      }
      alpha[i] = static_cast<float>(open) / static_cast<float>(options.rays);
    }
  });
  return alpha;
}

}  // namespace intrinsic::collection
