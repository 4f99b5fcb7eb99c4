#include "intrinsic/volume/raycast.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

constexpr int kTile = 8;  // pixels per side of a range tile

// Per tile of kTile x kTile pixels, the camera-z interval of the allocated blocks that
// project into it (the rays of the tile need only be marched there).
class RangeTiles {
 public:
  RangeTiles(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& camera_from_world,
             const RaycastOptions& options)
      : columns_((camera.width + kTile - 1) / kTile), rows_((camera.height + kTile - 1) / kTile),
        near_(static_cast<std::size_t>(columns_ * rows_)), far_(near_.size()) {
    for (auto& v : near_) v.store(std::numeric_limits<float>::infinity(), std::memory_order_relaxed);
    for (auto& v : far_) v.store(-std::numeric_limits<float>::infinity(), std::memory_order_relaxed);
    const float block_size = volume.voxel_size() * kBlockSide;
    parallel_for(volume.block_count(), [&](std::int64_t first, std::int64_t last) {
      for (std::int64_t b = first; b < last; ++b) {
        const Eigen::Vector3f origin = volume.block_coordinates(b).cast<float>() * block_size;
        float z_min = std::numeric_limits<float>::infinity(), z_max = -z_min;
        float u_min = z_min, u_max = -z_min, v_min = z_min, v_max = -z_min;
        bool straddles = false;  // a corner at or behind the camera plane
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3f p = camera_from_world * (origin + detail::corner_offset(c).cast<float>() * block_size);
          z_min = std::min(z_min, p.z());
          z_max = std::max(z_max, p.z());
          if (p.z() < 1e-3f) {
            straddles = true;
            continue;
          }
          const Eigen::Vector2f pixel = camera.project(p);
          u_min = std::min(u_min, pixel.x());
          u_max = std::max(u_max, pixel.x());
          v_min = std::min(v_min, pixel.y());
          v_max = std::max(v_max, pixel.y());
        }
        if (z_max < options.min_depth || z_min > options.max_depth) continue;
        int tx0 = 0, tx1 = columns_ - 1, ty0 = 0, ty1 = rows_ - 1;
        if (!straddles) {
          if (u_max < -0.5f || v_max < -0.5f || u_min > camera.width - 0.5f || v_min > camera.height - 0.5f) continue;
          tx0 = std::max(0, static_cast<int>(std::floor((u_min + 0.5f) / kTile)));
          tx1 = std::min(columns_ - 1, static_cast<int>(std::floor((u_max + 0.5f) / kTile)));
          ty0 = std::max(0, static_cast<int>(std::floor((v_min + 0.5f) / kTile)));
          ty1 = std::min(rows_ - 1, static_cast<int>(std::floor((v_max + 0.5f) / kTile)));
        }
        for (int ty = ty0; ty <= ty1; ++ty)
          for (int tx = tx0; tx <= tx1; ++tx) {
            const auto t = static_cast<std::size_t>(ty * columns_ + tx);
            atomic_min(near_[t], z_min);
            atomic_max(far_[t], z_max);
          }
      }
    });
  }

  // The interval for pixel (x, y); empty (near > far) when no block projects there.
  std::pair<float, float> range(int x, int y) const {
    const auto t = static_cast<std::size_t>((y / kTile) * columns_ + x / kTile);
    return {near_[t].load(std::memory_order_relaxed), far_[t].load(std::memory_order_relaxed)};
  }

 private:
  static void atomic_min(std::atomic<float>& target, float value) {
    float current = target.load(std::memory_order_relaxed);
    while (value < current && !target.compare_exchange_weak(current, value, std::memory_order_relaxed)) {
    }
  }
  static void atomic_max(std::atomic<float>& target, float value) {
    float current = target.load(std::memory_order_relaxed);
    while (value > current && !target.compare_exchange_weak(current, value, std::memory_order_relaxed)) {
    }
  }

  int columns_, rows_;
  std::vector<std::atomic<float>> near_, far_;
};

struct Ray {
  Eigen::Vector3f origin;     // in voxel units
  Eigen::Vector3f direction;  // in voxel units per metre of camera z
};

// Marches one ray; on a hit fills z (camera depth) and the cell at the surface point.
template <typename T>
bool march(const detail::GridView<T>& view, detail::BlockCache& cache, const Ray& ray, float z_begin,
           float z_end, float truncation_voxels, float step_fraction, float& z_hit, detail::Cell& cell) {
  const float voxel_step = 1.0f / ray.direction.norm();  // camera z per voxel along the ray
  float z = z_begin, previous_z = 0.0f, previous_tsdf = 0.0f;
  bool have_previous = false;
  while (z <= z_end) {
    const Eigen::Vector3f q = ray.origin + z * ray.direction;
    const Eigen::Vector3i voxel = detail::floor_vector(q);
    const Eigen::Vector3i block = TsdfVolume::block_of(voxel);
    const std::int64_t block_index = cache.find(*view.hash, block);
    if (block_index < 0) {
      // Skip to where the ray leaves this unallocated block.
      float exit = std::numeric_limits<float>::infinity();
      for (int a = 0; a < 3; ++a) {
        if (ray.direction[a] == 0.0f) continue;
        const float face = static_cast<float>((block[a] + (ray.direction[a] > 0.0f ? 1 : 0)) * kBlockSide);
        exit = std::min(exit, (face - q[a]) / ray.direction[a]);
      }
      z += std::max(exit, 0.0f) + 1e-3f * voxel_step;
      have_previous = false;
      continue;
    }
    const auto i = static_cast<std::size_t>(block_index * kBlockVoxels + TsdfVolume::local_index(voxel));
    if (!detail::observed(view, i)) {
      z += voxel_step;
      have_previous = false;
      continue;
    }
    const float tsdf = detail::decode(view.tsdf[i]);
    if (tsdf <= 0.0f) {
      if (!have_previous) return false;  // entered behind a surface: seen from its back
      // A crossing between previous_z and z: a secant estimate from the nearest-voxel values,
      // then Newton steps along the ray on the trilinear field until it is within 1% of a
      // voxel of zero.
      float zc = previous_z + (z - previous_z) * previous_tsdf / (previous_tsdf - tsdf);
      for (int iteration = 0;; ++iteration) {
        if (!detail::gather_cell(view, cache, ray.origin + zc * ray.direction, cell)) return false;
        const float f = detail::interpolate(cell);
        if (std::abs(f) * truncation_voxels < 0.01f) break;
        const float slope = detail::interpolant_gradient(cell).dot(ray.direction);
        if (!(slope < 0.0f) || iteration == 3) return false;
        zc -= f / slope;
        if (!(zc > previous_z - voxel_step && zc < z + voxel_step)) return false;
      }
      z_hit = zc;
      return true;
    }
    previous_z = z;
    previous_tsdf = tsdf;
    have_previous = true;
    z += std::max(1.0f, step_fraction * tsdf * truncation_voxels) * voxel_step;
  }
  return false;
}

template <typename T>
std::int64_t cast_rays(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
                       const Rigid3f& world_from_camera, const RaycastOptions& options, bool attributes,
                       RaycastResult& out) {
  const RangeTiles tiles(volume, camera, world_from_camera.inverse(), options);
  const float inv_voxel = 1.0f / volume.voxel_size();
  const Eigen::Matrix3f rotation = world_from_camera.linear();
  const Ray base{world_from_camera.translation() * inv_voxel, Eigen::Vector3f::Zero()};
  const float truncation_voxels = volume.options().truncation * inv_voxel;
  return parallel_reduce(
      camera.height, std::int64_t{0},
      [&](std::int64_t first, std::int64_t last) {
        detail::BlockCache cache;
        detail::Cell cell;
        std::int64_t hits = 0;
        for (auto y = static_cast<int>(first); y < last; ++y)
          for (int x = 0; x < camera.width; ++x) {
            // Every output pixel is written, hit or not, so buffers can be reused uncleared.
            float* depth = &out.depth(x, y);
            Eigen::Map<Eigen::Vector3f> vertex(out.vertices.pixel(x, y)), normal(out.normals.pixel(x, y));
            *depth = 0.0f;
            vertex.setZero();
            normal.setZero();
            if (attributes) {
              Eigen::Map<Eigen::Vector3f>(out.log_reflectance.pixel(x, y)).setZero();
              out.reflectance_weight(x, y) = 0.0f;
              out.stroke_id(x, y) = 0;
            }
            auto [z_begin, z_end] = tiles.range(x, y);
            z_begin = std::max(z_begin, options.min_depth);
            z_end = std::min(z_end, options.max_depth);
            if (!(z_begin <= z_end)) continue;
            Ray ray = base;
            ray.direction = rotation * camera.ray(static_cast<float>(x), static_cast<float>(y)) * inv_voxel;
            float z = 0.0f;
            if (!march(view, cache, ray, z_begin, z_end, truncation_voxels, options.step_fraction, z, cell)) continue;
            const Eigen::Vector3f gradient = detail::interpolant_gradient(cell);
            const float norm = gradient.norm();
            if (!(norm > 1e-6f)) continue;
            ++hits;
            *depth = z;
            vertex = (ray.origin + z * ray.direction) * volume.voxel_size();
            normal = gradient / norm;
            if (attributes) {
              VoxelSample sample;
              detail::interpolate_attributes(view, cell, sample);
              Eigen::Map<Eigen::Vector3f>(out.log_reflectance.pixel(x, y)) = sample.log_reflectance;
              out.reflectance_weight(x, y) = sample.reflectance_weight;
              out.stroke_id(x, y) = sample.stroke_id;
            }
          }
        return hits;
      },
      [](std::int64_t a, std::int64_t b) { return a + b; }, 4);
}

}  // namespace

void RaycastOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* what) {
    if (!ok) throw InvalidArgument(std::string("RaycastOptions.") + field + " " + what);
  };
  check(std::isfinite(min_depth) && min_depth > 0.0f, "min_depth", "must be positive");
  check(std::isfinite(max_depth) && max_depth > min_depth, "max_depth", "must exceed min_depth");
  check(min_weight >= 1 && min_weight <= 255, "min_weight", "must be in 1..255");
  check(std::isfinite(step_fraction) && step_fraction > 0.0f && step_fraction <= 1.0f, "step_fraction",
        "must be in (0, 1]");
}

std::string RaycastResult::brief() const {
  char text[128];
  std::snprintf(text, sizeof text, "%lld surface pixels, %.1f ms", static_cast<long long>(hits), milliseconds);
  return text;
}

void raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
             const RaycastOptions& options, RaycastResult& out) {
  camera.validate();
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  const bool attributes = options.attributes && volume.has_attributes();
  auto shape = [&](auto& image, int channels) {
    if (!image.same_size(camera.width, camera.height) || image.channels() != channels)
      image = std::decay_t<decltype(image)>(camera.width, camera.height, channels);
  };
  shape(out.depth, 1);
  shape(out.vertices, 3);
  shape(out.normals, 3);
  if (attributes) {
    shape(out.log_reflectance, 3);
    shape(out.reflectance_weight, 1);
    shape(out.stroke_id, 1);
  } else {
    out.log_reflectance = {};
    out.reflectance_weight = {};
    out.stroke_id = {};
  }
  out.hits = detail::with_view(volume, options.min_weight, [&](const auto& view) {
    return cast_rays(view, volume, camera, world_from_camera, options, attributes, out);
  });
  out.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

RaycastResult raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                      const RaycastOptions& options) {
  RaycastResult out;
  raycast(volume, camera, world_from_camera, options, out);
  return out;
}

}  // namespace intrinsic::volume
