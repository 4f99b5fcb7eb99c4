// Ray-cast stage: the surface cells splatted into each pixel's nearest crossing
// (raycast_stages.hpp).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "raycast_stages.hpp"

namespace intrinsic::volume::detail {
namespace {

using intrinsic::detail::Lanes;
using intrinsic::detail::use_avx2;

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// The trilinear field of a cell with corner values v (and differences[i] = v[2i + 1] - v[2i]) at
// the point l + t d of the cell's unit cube.
template <typename Floats>
[[gnu::always_inline]] inline void trilinear_on_ray(const std::array<float, 8>& v,
                                                    const std::array<float, 4>& differences,
                                                    const std::array<float, 3>& l, const std::array<Floats, 3>& d,
                                                    const Floats& t, Floats& out) {
  const Floats fx = l[0] + t * d[0], fy = l[1] + t * d[1], fz = l[2] + t * d[2];
  const Floats x00 = v[0] + fx * differences[0], x10 = v[2] + fx * differences[1];
  const Floats x01 = v[4] + fx * differences[2], x11 = v[6] + fx * differences[3];
  const Floats y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  out = y0 + fz * (y1 - y0);
}

// What splat_cell needs of a cell: its name, corners and position relative to the camera, and the
// rows and columns of its footprint in the band.
struct SplatCell {
  std::int32_t name;
  const std::array<float, 8>& v;
  const std::array<float, 4>& differences;  // v[2i + 1] - v[2i]
  const std::array<float, 3>& l;            // the camera centre relative to the cell's box
  const std::array<bool, 3>& inside;        // whether the camera lies between the box's a-faces
  const std::array<float, 6>& faces;        // SurfaceCells::faces
  int x0, x1, y0, y1;
};

// One cell's pixels in vectors of N lanes that cover N / kSpan rows of kSpan pixels each. A
// pixel's ray passes through the cell between the depths where it enters and leaves the cell's
// box (the slab method, in inverse depths, which are affine in the pixel); where the trilinear
// field is positive where it enters and not where it leaves (both clipped to the depth limits),
// the ray crosses the surface from the front in that cell; the other way round, from behind.
// Cells are disjoint along a ray, so the pixel keeps the nearest cell crossed, with the secant
// estimate of the crossing. Each lane computes what the others do for its pixel, so that any N
// gives the same bits.
template <int N, int kSpan>
[[gnu::always_inline]] inline void splat_cell(const ViewGeometry& geometry, const SplatCell& c, NearestCells& out) {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  constexpr int kRows = N / kSpan;
  Floats dx, dy;  // lane k's pixel offset in the vector's rows
  for (int k = 0; k < N; ++k) {
    dx[k] = static_cast<float>(k % kSpan);
    dy[k] = static_cast<float>(k / kSpan);
  }
  for (int y = c.y0; y <= c.y1; y += kRows) {
    const int rows = std::min(kRows, c.y1 - y + 1);  // rows of the band this vector may touch
    for (int x = c.x0; x <= c.x1; x += kSpan) {
      const Floats xs = static_cast<float>(x) + dx, ys = static_cast<float>(y) + dy;
      Floats old_depth{};
      Ints old_cell{};
      for (int g = 0; g < rows; ++g) {
        const std::size_t at = static_cast<std::size_t>(y + g) * out.stride + static_cast<std::size_t>(x);
        std::memcpy(reinterpret_cast<float*>(&old_depth) + g * kSpan, out.depth.data() + at, sizeof(float) * kSpan);
        std::memcpy(reinterpret_cast<std::int32_t*>(&old_cell) + g * kSpan, out.cell.data() + at,
                    sizeof(std::int32_t) * kSpan);
      }
      std::array<Floats, 3> d;
      Floats enter = Floats{} + kInfinity, leave = Floats{} - kInfinity;  // inverse depths
      for (int a = 0; a < 3; ++a) {
        d[a] = (geometry.ray_0[a] + ys * geometry.ray_y[a]) + xs * geometry.ray_x[a];
        const Floats w0 = d[a] * c.faces[a], w1 = d[a] * c.faces[a + 3];
        const Floats near = w0 > w1 ? w0 : w1, far = w0 > w1 ? w1 : w0;
        if (!c.inside[a]) enter = near < enter ? near : enter;
        const Floats exit = c.inside[a] ? near : far;
        leave = exit > leave ? exit : leave;
      }
      Floats t_in = 1.0f / enter, t_out = 1.0f / leave;
      t_in = t_in > geometry.depth_min ? t_in : geometry.depth_min;
      t_out = leave > 0.0f && t_out < geometry.depth_max ? t_out : geometry.depth_max;
      const Ints passes = (xs <= static_cast<float>(c.x1)) & (ys <= static_cast<float>(c.y1)) & (enter > 0.0f) &
                          (enter > leave) & (t_in < t_out) & (t_in < old_depth);
      // The field where the ray enters and where it leaves.
      Floats f_in, f_out;
      trilinear_on_ray(c.v, c.differences, c.l, d, t_in, f_in);
      trilinear_on_ray(c.v, c.differences, c.l, d, t_out, f_out);
      const Ints front = (f_in > 0.0f) & (f_out <= 0.0f), back = (f_in <= 0.0f) & (f_out > 0.0f);
      const Floats crossing = t_in + (t_out - t_in) * (f_in / (f_in - f_out));
      const Ints take = passes & (front | back);
      const Floats new_depth = take ? crossing : old_depth;
      const Ints new_cell = take ? (front ? c.name : ~c.name) : old_cell;
      for (int g = 0; g < rows; ++g) {
        const std::size_t at = static_cast<std::size_t>(y + g) * out.stride + static_cast<std::size_t>(x);
        std::memcpy(out.depth.data() + at, reinterpret_cast<const float*>(&new_depth) + g * kSpan,
                    sizeof(float) * kSpan);
        std::memcpy(out.cell.data() + at, reinterpret_cast<const std::int32_t*>(&new_cell) + g * kSpan,
                    sizeof(std::int32_t) * kSpan);
      }
    }
  }
}

// The cells whose footprints reach into band `band`, splatted into its rows in the cells' order.
template <int N>
[[gnu::always_inline]] inline void splat_band(const ViewGeometry& geometry, const std::vector<SurfaceCells>& parts,
                                              int band, NearestCells& out) {
  const int y_begin = band * kBand, y_end = std::min(geometry.camera.height, y_begin + kBand);
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const SurfaceCells& cells = parts[p];
    const auto b = static_cast<std::size_t>(band);
    for (std::int32_t j = cells.band_start[b]; j < cells.band_start[b + 1]; ++j) {
      const auto index = static_cast<std::size_t>(cells.band_cells[static_cast<std::size_t>(j)]);
      const SurfaceCells::Corners& corners = cells.corners[index];
      const std::array<float, 8>& v = corners.value;
      // The camera centre relative to the cell's box, [first + 0.5, first + 1.5] (voxel units).
      std::array<float, 3> l;
      std::array<bool, 3> inside;
      for (int a = 0; a < 3; ++a) {
        l[a] = geometry.origin[a] - (static_cast<float>(corners.first[a]) + 0.5f);
        inside[a] = l[a] >= 0.0f && l[a] <= 1.0f;
      }
      const std::array<float, 4> differences = {v[1] - v[0], v[3] - v[2], v[5] - v[4], v[7] - v[6]};
      const Footprint& f = cells.footprints[index];
      const SplatCell cell{cell_name(p, index), v, differences, l, inside, cells.faces[index],
                           f.x0, f.x1, std::max(f.y0, y_begin), std::min(f.y1, y_end - 1)};
      // A vector covers rows of N / 4, N / 2 or N pixels: footprints are mostly 3 to 6 pixels wide.
      const int width = f.x1 - f.x0 + 1;
      if (width <= N / 4)
        splat_cell<N, N / 4>(geometry, cell, out);
      else if (width <= N / 2)
        splat_cell<N, N / 2>(geometry, cell, out);
      else
        splat_cell<N, N>(geometry, cell, out);
    }
  }
}

void splat_band_baseline(const ViewGeometry& geometry, const std::vector<SurfaceCells>& parts, int band,
                         NearestCells& out) {
  splat_band<4>(geometry, parts, band, out);
}
INTRINSIC_TARGET_AVX2 void splat_band_avx2(const ViewGeometry& geometry, const std::vector<SurfaceCells>& parts,
                                           int band, NearestCells& out) {
  splat_band<8>(geometry, parts, band, out);
}

}  // namespace

// Splats every surface cell into the bands of rows its footprint covers, each band by one task.
void nearest_cells(const ViewGeometry& geometry, const std::vector<SurfaceCells>& parts, NearestCells& out) {
  const PinholeCamera& camera = geometry.camera;
  out.resize(camera.width, camera.height);
  const auto splat = use_avx2() ? &splat_band_avx2 : &splat_band_baseline;
  parallel_for(
      (camera.height + kBand - 1) / kBand,
      [&](std::int64_t first, std::int64_t last) {
        for (auto band = static_cast<int>(first); band < static_cast<int>(last); ++band) {
          const int y_begin = band * kBand, y_end = std::min(camera.height, y_begin + kBand);
          const auto rows = static_cast<std::ptrdiff_t>(y_begin) * out.stride;
          const auto size = static_cast<std::size_t>(y_end - y_begin) * static_cast<std::size_t>(out.stride);
          std::fill_n(out.depth.begin() + rows, size, kInfinity);
          std::fill_n(out.cell.begin() + rows, size, -1);
          splat(geometry, parts, band, out);
        }
      },
      1);
}

}  // namespace intrinsic::volume::detail
