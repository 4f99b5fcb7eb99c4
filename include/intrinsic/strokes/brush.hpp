#pragma once

#include <cstdint>
#include <string>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::strokes {

struct BrushSummary {
  std::int64_t surface_points = 0;  // stroke samples with a surface behind them in the view
  std::int64_t missed_points = 0;   // stroke samples where the view has no depth
  std::int64_t voxels = 0;          // voxels given the stroke's id
  double seconds = 0.0;

  std::string brief() const;
};

// The 3D brush of section 5.1: a 2D stroke drawn on a view is back-projected onto the surface
// through the view's depth (a ray-cast of the model, metres, 0 = no surface) and every surface
// voxel within the brush sphere around a back-projected point gets stroke id `id` (a later
// stroke overwrites an earlier one, as paint does). The polyline of `stroke.points` is sampled
// every half pixel, each sample with a sphere of radius radius_px * z / fx metres at its depth
// z; each of `stroke.pixels` is a sphere of half a pixel's footprint. Surface voxels are the
// observed ones within the volume's attribute band (|sdf| < attribute_band_voxels voxels),
// which ray casting and the mesh read stroke ids from; a sphere smaller than a voxel still
// marks the voxel containing its centre. Requires a volume with attributes and 1 <= id.
BrushSummary paint_stroke(volume::TsdfVolume& volume, const io::Stroke& stroke, std::uint8_t id,
                          const ImageF& view_depth, const PinholeCamera& camera, const Rigid3f& world_from_camera);

}  // namespace intrinsic::strokes
