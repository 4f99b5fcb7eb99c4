// Ray-cast stage: the pixels a block or a cell may cover, and the bands of rows a cell reaches
// into (raycast_stages.hpp).
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "intrinsic/core/lanes.hpp"
#include "raycast_stages.hpp"

namespace intrinsic::volume::detail {
namespace {

using intrinsic::detail::Lanes;
using intrinsic::detail::use_avx2;

// The footprints of cubes whose low corners are the voxel centres first(k) + 0.5 and whose sides
// are `size` voxels, N at a time: the pixels whose centres' rays may pass through the cube within
// the depth limits (all of them where a corner lies at or behind the camera plane). With `faces`,
// also the cubes' SurfaceCells::faces (for cells: size 1).
template <int N, typename First>
[[gnu::always_inline]] inline void cube_footprints(const ViewGeometry& geometry, std::size_t count, const First& first,
                                                   float size, Footprint* out, std::array<float, 6>* faces) {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  const PinholeCamera& camera = geometry.camera;
  // Corner c of a cube: its low corner's camera coordinates plus offset[c].
  std::array<Eigen::Vector3f, 8> offset;
  for (int c = 0; c < 8; ++c) offset[c] = geometry.camera_from_voxel * (size * corner_offset(c).cast<float>());
  const Eigen::Matrix3f& m = geometry.camera_from_voxel;
  const Eigen::Vector3f& t = geometry.camera_offset;
  for (std::size_t at = 0; at < count; at += N) {
    Ints first_x{}, first_y{}, first_z{};
    for (int k = 0; k < N && at + static_cast<std::size_t>(k) < count; ++k) {
      const std::array<std::int32_t, 4>& low = first(at + static_cast<std::size_t>(k));
      first_x[k] = low[0];
      first_y[k] = low[1];
      first_z[k] = low[2];
    }
    const Floats lx = __builtin_convertvector(first_x, Floats) + 0.5f;
    const Floats ly = __builtin_convertvector(first_y, Floats) + 0.5f;
    const Floats lz = __builtin_convertvector(first_z, Floats) + 0.5f;
    if (faces) {
      const Eigen::Vector3f& o = geometry.origin;
      const std::array<Floats, 3> relative = {o.x() - lx, o.y() - ly, o.z() - lz};
      std::array<Floats, 6> face;
      for (int a = 0; a < 3; ++a) {
        face[a] = -1.0f / relative[a];
        face[a + 3] = 1.0f / (1.0f - relative[a]);
      }
      for (int k = 0; k < N && at + static_cast<std::size_t>(k) < count; ++k)
        for (int a = 0; a < 6; ++a) faces[at + static_cast<std::size_t>(k)][a] = face[a][k];
    }
    const Floats px = m(0, 0) * lx + m(0, 1) * ly + m(0, 2) * lz + t.x();
    const Floats py = m(1, 0) * lx + m(1, 1) * ly + m(1, 2) * lz + t.y();
    const Floats pz = m(2, 0) * lx + m(2, 1) * ly + m(2, 2) * lz + t.z();
    Floats z_min = pz + offset[0].z(), z_max = z_min, u_min = (px + offset[0].x()) / z_min, u_max = u_min,
           v_min = (py + offset[0].y()) / z_min, v_max = v_min;
    for (int c = 1; c < 8; ++c) {
      const Floats z = pz + offset[c].z();
      const Floats u = (px + offset[c].x()) / z, w = (py + offset[c].y()) / z;
      z_min = z < z_min ? z : z_min;
      z_max = z > z_max ? z : z_max;
      u_min = u < u_min ? u : u_min;
      u_max = u > u_max ? u : u_max;
      v_min = w < v_min ? w : v_min;
      v_max = w > v_max ? w : v_max;
    }
    Ints x0, x1, y0, y1;
    intrinsic::detail::floor_lanes(-(camera.fx * u_min + camera.cx), x0);
    intrinsic::detail::floor_lanes(camera.fx * u_max + camera.cx, x1);
    intrinsic::detail::floor_lanes(-(camera.fy * v_min + camera.cy), y0);
    intrinsic::detail::floor_lanes(camera.fy * v_max + camera.cy, y1);
    const Ints outside = (z_max < geometry.depth_min) | (z_min > geometry.depth_max);
    const Ints straddles = z_min < 1e-3f;
    for (int k = 0; k < N && at + static_cast<std::size_t>(k) < count; ++k) {
      Footprint& f = out[at + static_cast<std::size_t>(k)];
      if (outside[k])
        f = Footprint{};
      else if (straddles[k])
        f = {0, camera.width - 1, 0, camera.height - 1};
      else
        f = {std::max(0, -x0[k]), std::min(camera.width - 1, x1[k]), std::max(0, -y0[k]),
             std::min(camera.height - 1, y1[k])};
    }
  }
}

// cube_footprints for cells (with their faces) and for blocks, on the CPU's path.
void cell_footprints_baseline(const ViewGeometry& geometry, SurfaceCells& cells) {
  cube_footprints<4>(geometry, cells.size(), [&](std::size_t k) -> const auto& { return cells.corners[k].first; },
                     1.0f, cells.footprints.data(), cells.faces.data());
}
INTRINSIC_TARGET_AVX2 void cell_footprints_avx2(const ViewGeometry& geometry, SurfaceCells& cells) {
  cube_footprints<8>(geometry, cells.size(), [&](std::size_t k) -> const auto& { return cells.corners[k].first; },
                     1.0f, cells.footprints.data(), cells.faces.data());
}
void block_footprints_baseline(const ViewGeometry& geometry, const std::vector<std::array<std::int32_t, 4>>& low,
                               std::vector<Footprint>& out) {
  cube_footprints<4>(geometry, low.size(), [&](std::size_t k) -> const auto& { return low[k]; },
                     static_cast<float>(kBlockSide), out.data(), nullptr);
}
INTRINSIC_TARGET_AVX2 void block_footprints_avx2(const ViewGeometry& geometry,
                                                 const std::vector<std::array<std::int32_t, 4>>& low,
                                                 std::vector<Footprint>& out) {
  cube_footprints<8>(geometry, low.size(), [&](std::size_t k) -> const auto& { return low[k]; },
                     static_cast<float>(kBlockSide), out.data(), nullptr);
}

}  // namespace

void block_footprints(const ViewGeometry& geometry, const std::vector<std::array<std::int32_t, 4>>& low,
                      std::vector<Footprint>& out) {
  (use_avx2() ? &block_footprints_avx2 : &block_footprints_baseline)(geometry, low, out);
}

void SurfaceCells::finish(const ViewGeometry& geometry) {
  const std::size_t n = size();
  footprints.resize(n);
  faces.resize(n);
  (use_avx2() ? &cell_footprints_avx2 : &cell_footprints_baseline)(geometry, *this);
  const int bands = (geometry.camera.height + kBand - 1) / kBand;
  band_start.assign(static_cast<std::size_t>(bands) + 1, 0);
  for (const Footprint& f : footprints)
    if (!f.empty())
      for (int band = f.y0 / kBand; band <= f.y1 / kBand; ++band) ++band_start[static_cast<std::size_t>(band) + 1];
  for (int band = 0; band < bands; ++band)
    band_start[static_cast<std::size_t>(band) + 1] += band_start[static_cast<std::size_t>(band)];
  band_cells.resize(static_cast<std::size_t>(band_start.back()));
  std::vector<std::int32_t> fill(band_start.begin(), band_start.end() - 1);
  for (std::size_t k = 0; k < n; ++k) {
    const Footprint& f = footprints[k];
    if (f.empty()) continue;
    for (int band = f.y0 / kBand; band <= f.y1 / kBand; ++band)
      band_cells[static_cast<std::size_t>(fill[static_cast<std::size_t>(band)]++)] = static_cast<std::int32_t>(k);
  }
}

}  // namespace intrinsic::volume::detail
