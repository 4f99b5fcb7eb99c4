#pragma once

#include <cstdint>
#include <string>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::volume {

struct RaycastOptions {
  // Range searched along each ray, as camera z (metres).
  float min_depth = 0.1f;
  float max_depth = 4.0f;
  // Voxels observed fewer times count as unknown.
  int min_weight = 1;
  // Fraction of the TSDF distance taken as the next step while marching (< 1 leaves a margin
  // for the truncation and interpolation error of the field).
  float step_fraction = 0.8f;
  // Also interpolate log-reflectance and stroke ids (when the volume stores them).
  bool attributes = true;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// What a camera sees of the volume's zero level set. Pixels without a surface hold 0 in every
// channel (depth 0 = no surface, as in depth maps).
struct RaycastResult {
  ImageF depth;     // camera z, metres
  ImageF vertices;  // world coordinates, 3 channels
  ImageF normals;   // world, unit, pointing out of the surface (towards free space), 3 channels
  // With attributes: interpolated log-reflectance (3 channels), its interpolated weight (0 where
  // no voxel around the surface point has any) and the nearest voxel's stroke id.
  ImageF log_reflectance;
  ImageF reflectance_weight;
  ImageU8 stroke_id;
  std::int64_t hits = 0;
  double milliseconds = 0.0;

  std::string brief() const;
};

// Marches every pixel's ray through the allocated blocks, from just before the nearest surface
// cell it can meet (8 observed voxel centres with both signs), with steps of the TSDF distance,
// and finds the first + to - crossing of the trilinear field (refined by Newton steps along
// the ray, or bisection where they leave the bracket; a ray whose voxel samples change sign where
// the trilinear field does not, as where it grazes a rim, marches on). Normals are the normalised gradient of
// the trilinear interpolant at the surface point.
RaycastResult raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                      const RaycastOptions& options = {});
// The same into `out`, reusing its images where they have the right size.
void raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
             const RaycastOptions& options, RaycastResult& out);

}  // namespace intrinsic::volume
