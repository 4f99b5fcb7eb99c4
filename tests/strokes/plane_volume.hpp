#pragma once

// The scene of the 3D stroke tests: a fronto-parallel plane at z = 1 m fused into a TSDF volume
// from one identity-pose view, with a reflectance per pixel column.

#include <cmath>
#include <cstdint>
#include <functional>
#include <set>

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::strokes::test {

// 160x120, fx = fy = 120: at 1 m a pixel spans 1/120 m.
inline PinholeCamera plane_camera() {
  PinholeCamera camera;
  camera.width = 160;
  camera.height = 120;
  camera.fx = camera.fy = 120.0f;
  camera.cx = 79.5f;
  camera.cy = 59.5f;
  return camera;
}

inline volume::VolumeOptions plane_options() {
  volume::VolumeOptions options;
  options.attributes = true;
  options.voxel_size = 0.01f;
  options.truncation = 0.04f;
  return options;
}

// The plane z = 1 seen by plane_camera() at the identity, with the linear reflectance
// albedo(x) at pixel column x fused as log-reflectance.
inline volume::TsdfVolume plane_volume(const std::function<Eigen::Vector3f(int)>& albedo) {
  const PinholeCamera camera = plane_camera();
  const ImageF depth(camera.width, camera.height, 1, 1.0f);
  ImageF log_reflectance(camera.width, camera.height, 3);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x)
      for (int c = 0; c < 3; ++c) log_reflectance(x, y, c) = std::log(albedo(x)[c]);
  volume::TsdfVolume volume(plane_options());
  volume::FrameAttributes attributes;
  attributes.log_reflectance = &log_reflectance;
  volume.integrate(depth, camera, Rigid3f::Identity(), attributes);
  return volume;
}

// Observed voxels within the attribute band, as the strokes module defines surface voxels.
inline bool is_surface_voxel(const volume::TsdfVolume& volume, std::int64_t i) {
  return volume.weight(i) > 0 &&
         std::abs(volume.tsdf(i)) * volume.options().truncation <
             volume.options().attribute_band_voxels * volume.voxel_size();
}

// The indices of the voxels whose stroke id is `id`.
inline std::set<std::int64_t> voxels_of(const volume::TsdfVolume& volume, std::uint8_t id) {
  std::set<std::int64_t> out;
  const volume::ConstVoxelArrays arrays = volume.arrays();
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i)
    if (arrays.stroke_id[i] == id) out.insert(i);
  return out;
}

}  // namespace intrinsic::strokes::test
