#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::volume {

struct RaycastOptions {
  // Range searched along each ray, as camera z (metres).
  float depth_min = 0.1f;
  float depth_max = 4.0f;
  // Voxels observed fewer times count as unknown.
  int min_weight = 1;
  // Also interpolate log-reflectance and stroke ids (when the volume stores them).
  bool attributes = true;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// Working memory of a ray-cast, kept in its result so that casting again into the same result
// does not allocate it anew. Not part of the output: a copy starts empty.
class RaycastWorkspace {
 public:
  struct Buffers;
  RaycastWorkspace();
  ~RaycastWorkspace();
  RaycastWorkspace(const RaycastWorkspace&);
  RaycastWorkspace(RaycastWorkspace&&) noexcept;
  RaycastWorkspace& operator=(const RaycastWorkspace&);
  RaycastWorkspace& operator=(RaycastWorkspace&&) noexcept;
  Buffers& buffers();

 private:
  std::unique_ptr<Buffers> buffers_;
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
  double seconds = 0.0;  // wall time of the ray-cast
  RaycastWorkspace workspace;

  std::string brief() const;
};

// The first surface along every pixel's ray, within [depth_min, depth_max]. The surface cells
// (8 observed voxel centres with both signs among them; the trilinear field has no zeros
// elsewhere) are splatted into the image: where a pixel's ray enters a cell with the field
// positive and leaves it with the field not positive, it crosses the surface there, and the
// nearest such cell holds the pixel's hit; where the nearest crossing goes the other way, the ray
// meets the surface from behind and sees nothing. The crossing is then found by Newton steps
// along the ray on the trilinear field, or bisection where they fail. A ray that enters and
// leaves a cell on the positive side (grazing a rim) goes on to the cells behind. Normals are
// the normalised gradient of the trilinear interpolant at the surface point.
RaycastResult raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                      const RaycastOptions& options = {});
// The same into `out`, reusing its images where they have the right size.
void raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
             const RaycastOptions& options, RaycastResult& out);

}  // namespace intrinsic::volume
