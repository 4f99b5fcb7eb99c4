// The ray caster's stages and what passes between them; raycast.hpp describes the method.
//
//   raycast_cells.cpp       surface_cells: the surface cells of the blocks in view, by parts;
//   raycast_footprints.cpp  block_footprints, SurfaceCells::finish: the pixels a block or cell
//                           may cover, and the bands of rows each cell reaches into;
//   raycast_splat.cpp       nearest_cells: per pixel, the nearest cell its ray crosses the
//                           surface in, and the crossing's depth estimate;
//   raycast_solve.cpp       solve_rays: the crossing solved along each pixel's ray, written out.
//
// raycast.cpp runs them in that order (cast_rays) and holds the public entry points. The vector
// kernels follow lanes.hpp: an always-inlined template over the lane count N, instantiated for
// the baseline and for AVX2 in the stage's own file, picked there with use_avx2().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "intrinsic/volume/raycast.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume::detail {

// The view in the volume's voxel units (world / voxel_size), where voxel centres lie at
// integer + 0.5.
struct ViewGeometry {
  ViewGeometry(const TsdfVolume& volume, const PinholeCamera& view_camera, const Rigid3f& world_from_camera,
               const RaycastOptions& options)
      : camera(view_camera), depth_min(options.depth_min), depth_max(options.depth_max) {
    const float voxel = volume.voxel_size();
    const Rigid3f camera_from_world = world_from_camera.inverse();
    camera_from_voxel = camera_from_world.linear() * voxel;
    camera_offset = camera_from_world.translation();
    origin = world_from_camera.translation() / voxel;
    const Eigen::Matrix3f rotation = world_from_camera.linear() / voxel;
    ray_0 = rotation * camera.ray(0.0f, 0.0f);
    ray_x = rotation * (camera.ray(1.0f, 0.0f) - camera.ray(0.0f, 0.0f));
    ray_y = rotation * (camera.ray(0.0f, 1.0f) - camera.ray(0.0f, 0.0f));
  }
  PinholeCamera camera;
  float depth_min, depth_max;
  Eigen::Matrix3f camera_from_voxel;  // camera coordinates of q: camera_from_voxel q + camera_offset
  Eigen::Vector3f camera_offset;
  Eigen::Vector3f origin;  // the camera centre
  // The ray of pixel (x, y) in voxel units per metre of camera z: ray_0 + x ray_x + y ray_y.
  Eigen::Vector3f ray_0, ray_x, ray_y;
};

// The pixels whose centres' rays may pass through a box, within the depth limits; empty when
// x0 > x1.
struct Footprint {
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  bool empty() const { return x0 > x1 || y0 > y1; }
};

// The surface cells in view: cells of 8 observed voxel centres with both signs among them (the
// trilinear field has no other zeros), each with its corners' values and its footprint.
struct SurfaceCells {
  // A cell's corners together, as the ray-cast reads them for one pixel at a time.
  struct Corners {
    std::array<float, 8> value;        // corner c's (detail::corner_offset)
    std::array<std::int32_t, 4> first;  // the voxel of corner 0 (and padding)
  };
  std::vector<Corners> corners;
  std::vector<Footprint> footprints;
  // Per axis a, the inverse depth where a ray meets the cell's low and high a-faces, over the
  // ray's axis-a component (in voxel units): -1 / l[a] and 1 / (1 - l[a]), where l is the camera
  // centre relative to the cell's box [first + 0.5, first + 1.5].
  std::vector<std::array<float, 6>> faces;
  // The cells whose footprints reach into band b of kBand rows: band_cells[band_start[b],
  // band_start[b + 1]), in the cells' order.
  std::vector<std::int32_t> band_start, band_cells;

  std::size_t size() const { return corners.size(); }
  // Sets the footprints and the bands of the cells whose corners were appended.
  void finish(const ViewGeometry& geometry);
};

// Rows of pixels per splatting task.
constexpr int kBand = 16;

// Surface cells are listed by parts of kBlocksPerPart blocks, and named by their part and index
// in it: a part holds at most 2^15 cells, and a volume at most 2^31 / 512 blocks, so a name
// fits in 31 bits.
constexpr std::int64_t kBlocksPerPart = 64;
constexpr int kIndexBits = 15;
inline std::int32_t cell_name(std::size_t part, std::size_t index) {
  return static_cast<std::int32_t>((part << kIndexBits) | index);
}
// The corners of the cell named `name`.
inline const SurfaceCells::Corners& corners_of(const std::vector<SurfaceCells>& parts, std::int32_t name) {
  const auto part = static_cast<std::size_t>(name >> kIndexBits);
  return parts[part].corners[static_cast<std::size_t>(name & ((1 << kIndexBits) - 1))];
}

// Per pixel, the nearest surface cell where its ray crosses the surface (splat_band) and the
// depth estimated there: the cell's name (cell_name) where the ray crosses from the front; a
// negative value where it crosses from behind (~name) or nowhere (-1), both no hit.
struct NearestCells {
  static constexpr int kPad = 8;  // a row's last vector may reach this far past its end
  void resize(int width, int height) {
    stride = width + kPad;
    depth.resize(static_cast<std::size_t>(stride) * height);
    cell.resize(static_cast<std::size_t>(stride) * height);
  }
  int stride = 0;
  std::vector<float> depth;
  std::vector<std::int32_t> cell;  // -1 where none
};

// What a ray-cast writes, and what it needs to solve a pixel's crossing.
template <typename T>
struct Solve {
  const GridView<T>& view;
  const ViewGeometry& geometry;
  const std::vector<SurfaceCells>& parts;
  const NearestCells& nearest;
  float voxel_size;
  float tolerance;  // of the field at a crossing, in TSDF units
  bool attributes;
  RaycastResult& out;
};

// The stages, in the order cast_rays runs them. Those over T are instantiated for the TSDF's
// two storage types (std::int16_t, float) in their files.

// The surface cells in view, by parts of kBlocksPerPart blocks (raycast_cells.cpp).
template <typename T>
void surface_cells(const GridView<T>& view, const TsdfVolume& volume, const ViewGeometry& geometry,
                   std::vector<SurfaceCells>& parts);

// The footprints of the blocks of kBlockSide voxels whose first voxels are `low`
// (raycast_footprints.cpp, beside SurfaceCells::finish).
void block_footprints(const ViewGeometry& geometry, const std::vector<std::array<std::int32_t, 4>>& low,
                      std::vector<Footprint>& out);

// Splats every surface cell into the bands of rows its footprint covers (raycast_splat.cpp).
void nearest_cells(const ViewGeometry& geometry, const std::vector<SurfaceCells>& parts, NearestCells& out);

// Solves and writes every row of s.out from s.nearest; returns the hits (raycast_solve.cpp).
template <typename T>
std::int64_t solve_rays(const Solve<T>& s);

}  // namespace intrinsic::volume::detail
