#include "intrinsic/volume/raycast.hpp"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/timer.hpp"
#include "raycast_stages.hpp"

namespace intrinsic::volume {

struct RaycastWorkspace::Buffers {
  std::vector<detail::SurfaceCells> parts;
  detail::NearestCells nearest;
};

namespace {

// The stages of raycast_stages.hpp, in order.
template <typename T>
std::int64_t cast_rays(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
                       const Rigid3f& world_from_camera, const RaycastOptions& options, bool attributes,
                       RaycastResult& out) {
  const detail::ViewGeometry geometry(volume, camera, world_from_camera, options);
  RaycastWorkspace::Buffers& buffers = out.workspace.buffers();
  detail::surface_cells(view, volume, geometry, buffers.parts);
  detail::nearest_cells(geometry, buffers.parts, buffers.nearest);
  const float truncation_voxels = volume.options().truncation / volume.voxel_size();
  const float tolerance = 0.01f / truncation_voxels;  // 1% of a voxel, in TSDF units
  const detail::Solve<T> solve{
      view, geometry, buffers.parts, buffers.nearest, volume.voxel_size(), tolerance, attributes, out};
  return detail::solve_rays(solve);
}

}  // namespace

RaycastWorkspace::RaycastWorkspace() = default;
RaycastWorkspace::~RaycastWorkspace() = default;
RaycastWorkspace::RaycastWorkspace(const RaycastWorkspace&) {}
RaycastWorkspace::RaycastWorkspace(RaycastWorkspace&&) noexcept = default;
RaycastWorkspace& RaycastWorkspace::operator=(const RaycastWorkspace&) { return *this; }
RaycastWorkspace& RaycastWorkspace::operator=(RaycastWorkspace&&) noexcept = default;
RaycastWorkspace::Buffers& RaycastWorkspace::buffers() {
  if (!buffers_) buffers_ = std::make_unique<Buffers>();
  return *buffers_;
}

void RaycastOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* what) {
    if (!ok) throw InvalidArgument(std::string("RaycastOptions.") + field + " " + what);
  };
  check(std::isfinite(depth_min) && depth_min > 0.0f, "depth_min", "must be positive");
  check(std::isfinite(depth_max) && depth_max > depth_min, "depth_max", "must exceed depth_min");
  check(min_weight >= 1 && min_weight <= 255, "min_weight", "must be in 1..255");
}

std::string RaycastResult::brief() const {
  char text[128];
  std::snprintf(text, sizeof text, "%lld surface pixels, %.1f ms", static_cast<long long>(hits), 1000.0 * seconds);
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
  out.seconds = seconds_since(start);
}

RaycastResult raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                      const RaycastOptions& options) {
  RaycastResult out;
  raycast(volume, camera, world_from_camera, options, out);
  return out;
}

}  // namespace intrinsic::volume
