#include "intrinsic/volume/raycast.hpp"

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

// Per pixel, the camera-z interval where a ray can meet the surface: the union of the
// projections of each block's surface band, the box around its voxels with |tsdf| < 1 (observed
// and not truncated; a first crossing lies inside such a box). Rays start there rather than at
// the camera, mostly a few centimetres before their hit.
class RangeImage {
 public:
  template <typename T>
  RangeImage(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
             const Rigid3f& camera_from_world, const RaycastOptions& options)
      : width_(camera.width),
        near_(static_cast<std::size_t>(camera.width) * camera.height, std::numeric_limits<float>::infinity()),
        far_(near_.size(), 0.0f) {
    // The blocks' projected bounding rectangles, then rasterised by bands of rows, each band by
    // one task, so that no two tasks write the same pixel.
    std::vector<Footprint> footprints(static_cast<std::size_t>(volume.block_count()));
    parallel_for(volume.block_count(), [&](std::int64_t first, std::int64_t last) {
      for (std::int64_t b = first; b < last; ++b) {
        Eigen::Vector3i low, high;
        if (!surface_band(view, b, low, high)) continue;
        const Eigen::Vector3i voxel = volume.block_coordinates(b) * kBlockSide + low;
        // Voxel centres of the band, widened by half a voxel on each side.
        footprints[static_cast<std::size_t>(b)] =
            project(voxel.cast<float>() * volume.voxel_size(), (high - low + Eigen::Vector3i::Ones()).cast<float>() * volume.voxel_size(),
                    camera, camera_from_world, options);
      }
    });
    constexpr int kBand = 16;
    parallel_for(
        (camera.height + kBand - 1) / kBand,
        [&](std::int64_t first, std::int64_t last) {
          const int y_begin = static_cast<int>(first) * kBand;
          const int y_end = std::min(camera.height, static_cast<int>(last) * kBand);
          for (const Footprint& f : footprints) {
            if (f.x0 > f.x1 || f.y1 < y_begin || f.y0 >= y_end) continue;
            for (int y = std::max(f.y0, y_begin); y <= std::min(f.y1, y_end - 1); ++y) {
              float* near = &near_[static_cast<std::size_t>(y) * width_];
              float* far = &far_[static_cast<std::size_t>(y) * width_];
              for (int x = f.x0; x <= f.x1; ++x) {
                near[x] = std::min(near[x], f.z_min);
                far[x] = std::max(far[x], f.z_max);
              }
            }
          }
        },
        1);
  }

  // The interval for pixel (x, y); empty (near > far) when no block projects there.
  std::pair<float, float> range(int x, int y) const {
    const auto i = static_cast<std::size_t>(y) * width_ + static_cast<std::size_t>(x);
    return {near_[i], far_[i]};
  }

 private:
  struct Footprint {
    int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // pixel rectangle, empty when x0 > x1
    float z_min = 0.0f, z_max = 0.0f;
  };

  // The local voxel box [low, high] of a block's voxels with |tsdf| < 1; false if there are none.
  template <typename T>
  static bool surface_band(const detail::GridView<T>& view, std::int64_t block, Eigen::Vector3i& low,
                           Eigen::Vector3i& high) {
    low = Eigen::Vector3i::Constant(kBlockSide);
    high = Eigen::Vector3i::Constant(-1);
    const T* tsdf = view.tsdf + block * kBlockVoxels;
    const T limit = detail::encode<T>(1.0f);
    for (int i = 0; i < kBlockVoxels; ++i) {
      const T v = tsdf[i];
      if (v == detail::kUnobserved<T> || v >= limit || v <= -limit) continue;
      const Eigen::Vector3i local(i & 7, (i >> 3) & 7, i >> 6);
      low = low.cwiseMin(local);
      high = high.cwiseMax(local);
    }
    return high.x() >= 0;
  }

  // The footprint of the box [origin, origin + size] (metres, world).
  static Footprint project(const Eigen::Vector3f& origin, const Eigen::Vector3f& size, const PinholeCamera& camera,
                           const Rigid3f& camera_from_world, const RaycastOptions& options) {
    Footprint f;
    float z_min = std::numeric_limits<float>::infinity(), z_max = -z_min;
    float u_min = z_min, u_max = -z_min, v_min = z_min, v_max = -z_min;
    bool straddles = false;  // a corner at or behind the camera plane
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3f p = camera_from_world * (origin + detail::corner_offset(c).cast<float>().cwiseProduct(size));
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
    if (z_max < options.min_depth || z_min > options.max_depth) return f;
    f.z_min = z_min;
    f.z_max = z_max;
    if (straddles) {  // covers whatever it may: the whole image
      f.x0 = 0;
      f.x1 = camera.width - 1;
      f.y0 = 0;
      f.y1 = camera.height - 1;
      return f;
    }
    // Pixels whose centre lies within the rectangle, widened by one for the pixel's extent.
    f.x0 = std::max(0, detail::floor_to_int(u_min));
    f.x1 = std::min(camera.width - 1, detail::floor_to_int(u_max) + 1);
    f.y0 = std::max(0, detail::floor_to_int(v_min));
    f.y1 = std::min(camera.height - 1, detail::floor_to_int(v_max) + 1);
    return f;
  }

  int width_;
  std::vector<float> near_, far_;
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
      if (!detail::gather_cell(view, cache, ray.origin + zc * ray.direction, cell)) return false;
      for (int iteration = 0;; ++iteration) {
        const float f = detail::interpolate(cell);
        if (std::abs(f) * truncation_voxels < 0.01f) break;
        const float slope = detail::interpolant_gradient(cell).dot(ray.direction);
        if (!(slope < 0.0f) || iteration == 3) return false;
        zc -= f / slope;
        if (!(zc > previous_z - voxel_step && zc < z + voxel_step)) return false;
        // Still inside the same cell: only the position within it changes.
        const Eigen::Vector3f fraction =
            (ray.origin + zc * ray.direction).array() - 0.5f - cell.first.cast<float>().array();
        if ((fraction.array() >= 0.0f).all() && (fraction.array() <= 1.0f).all())
          cell.fraction = fraction;
        else if (!detail::gather_cell(view, cache, ray.origin + zc * ray.direction, cell))
          return false;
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
  const RangeImage ranges(view, volume, camera, world_from_camera.inverse(), options);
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
            auto [z_begin, z_end] = ranges.range(x, y);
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
