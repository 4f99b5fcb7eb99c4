// Ray-cast stage: each pixel's crossing solved along its ray and written out
// (raycast_stages.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "raycast_stages.hpp"

namespace intrinsic::volume::detail {
namespace {

using intrinsic::detail::Lanes;
using intrinsic::detail::use_avx2;

// The trilinear field's zero on the ray origin + t direction near t (camera z), where Newton
// steps failed, starting in `cell` (first corner and corners' values set): a bracket of a sign
// change found in half-voxel steps around t, then bisected. On success t is the zero and `cell`
// the cell it lies in, with its fraction; false where no crossing is found or a cell needed has
// an unobserved corner.
template <typename T>
bool bisect_zero(const GridView<T>& view, BlockCache& blocks, const Eigen::Vector3f& origin,
                 const Eigen::Vector3f& direction, float voxel_step, float tolerance, float& t, Cell& cell) {
  // The field at z into f; false where unobserved.
  auto value_at = [&](float z, float& f) {
    const Eigen::Vector3f q = origin + z * direction;
    const Eigen::Vector3f fraction = q.array() - 0.5f - cell.first.cast<float>().array();
    if (fraction.minCoeff() >= 0.0f && fraction.maxCoeff() <= 1.0f)
      cell.fraction = fraction;
    else if (!gather_cell(view, blocks, q, cell))
      return false;
    f = interpolate(cell);
    return true;
  };
  const float start = t;
  float f = 0.0f;
  // The bracket [front, back]: the field > 0 at front, <= 0 at back.
  float front = start, back = start, f_start = 0.0f;
  if (!value_at(start, f_start)) return false;
  const float half = 0.5f * voxel_step;
  bool bracketed = false;
  for (int move = 1; move <= 4 && !bracketed; ++move) {
    const float z = f_start > 0.0f ? start + static_cast<float>(move) * half : start - static_cast<float>(move) * half;
    if (!value_at(z, f)) return false;
    bracketed = (f > 0.0f) != (f_start > 0.0f);
    (f > 0.0f ? front : back) = z;
  }
  if (!bracketed) return false;
  t = back;
  if (!value_at(t, f)) return false;
  while (back - front > 0.01f * voxel_step && !(std::abs(f) < tolerance)) {
    t = 0.5f * (front + back);
    if (!value_at(t, f)) return false;
    (f > 0.0f ? front : back) = t;
  }
  return true;
}

// Writes the attributes of pixel (x, y)'s surface point, in `cell` (first corner and fraction set).
template <typename T>
void write_attributes(const Solve<T>& s, BlockCache& blocks, int x, int y, Cell& cell) {
  if (!cell_indices(*s.view.hash, blocks, cell)) return;
  VoxelSample sample;
  interpolate_attributes(s.view, cell, sample);
  Eigen::Map<Eigen::Vector3f>(s.out.log_reflectance.pixel(x, y)) = sample.log_reflectance;
  s.out.reflectance_weight(x, y) = sample.reflectance_weight;
  s.out.stroke_id(x, y) = sample.stroke_id;
}

// Writes the surface point of pixel (x, y): the zero at camera z t on its ray, in `cell` (first
// corner, values and fraction set), with the field's gradient there; false where the gradient
// vanishes (no normal, no hit).
template <typename T>
bool write_hit(const Solve<T>& s, BlockCache& blocks, int x, int y, float t, const Eigen::Vector3f& direction,
               Cell& cell, const Eigen::Vector3f& gradient) {
  const float norm = gradient.norm();
  if (!(norm > 1e-6f)) return false;
  s.out.depth(x, y) = t;
  Eigen::Map<Eigen::Vector3f>(s.out.vertices.pixel(x, y)) = (s.geometry.origin + t * direction) * s.voxel_size;
  Eigen::Map<Eigen::Vector3f>(s.out.normals.pixel(x, y)) = gradient / norm;
  if (s.attributes) write_attributes(s, blocks, x, y, cell);
  return true;
}

// Whether any lane of a mask is set, tested by words of 64 bits.
template <int kBytes>
struct Words {
  typedef std::int64_t Type __attribute__((vector_size(kBytes)));
};
template <typename Ints>
[[gnu::always_inline]] inline bool any_lane(const Ints& mask) {
  const auto words = reinterpret_cast<const typename Words<sizeof(Ints)>::Type&>(mask);
  std::int64_t any = 0;
  for (std::size_t w = 0; w < sizeof(Ints) / sizeof(std::int64_t); ++w) any |= words[w];
  return any != 0;
}

// v[c][k] = values[k][c]: the corner values of lane k's cell, by corner, transposed by shuffles.
template <int N, typename Floats>
[[gnu::always_inline]] inline void transpose_corners(const std::array<const float*, N>& values,
                                                     std::array<Floats, 8>& v) {
  if constexpr (N == 8) {
    std::array<Floats, 8> r;
    for (int k = 0; k < 8; ++k) std::memcpy(&r[k], values[k], sizeof(Floats));
    std::array<Floats, 8> t, u;
    for (int k = 0; k < 8; k += 2) {  // pairs of rows, interleaved within each half
      t[k] = __builtin_shufflevector(r[k], r[k + 1], 0, 8, 1, 9, 4, 12, 5, 13);
      t[k + 1] = __builtin_shufflevector(r[k], r[k + 1], 2, 10, 3, 11, 6, 14, 7, 15);
    }
    for (int k = 0; k < 8; k += 4)  // quadruples of rows
      for (int h = 0; h < 2; ++h) {
        u[k + 2 * h] = __builtin_shufflevector(t[k + h], t[k + h + 2], 0, 1, 8, 9, 4, 5, 12, 13);
        u[k + 2 * h + 1] = __builtin_shufflevector(t[k + h], t[k + h + 2], 2, 3, 10, 11, 6, 7, 14, 15);
      }
    for (int c = 0; c < 4; ++c) {  // the halves: corners c and c + 4
      v[c] = __builtin_shufflevector(u[c], u[c + 4], 0, 1, 2, 3, 8, 9, 10, 11);
      v[c + 4] = __builtin_shufflevector(u[c], u[c + 4], 4, 5, 6, 7, 12, 13, 14, 15);
    }
  } else {
    static_assert(N == 4);
    for (int half = 0; half < 2; ++half) {
      std::array<Floats, 4> r;
      for (int k = 0; k < 4; ++k) std::memcpy(&r[k], values[k] + 4 * half, sizeof(Floats));
      const Floats t0 = __builtin_shufflevector(r[0], r[1], 0, 4, 1, 5);
      const Floats t1 = __builtin_shufflevector(r[0], r[1], 2, 6, 3, 7);
      const Floats t2 = __builtin_shufflevector(r[2], r[3], 0, 4, 1, 5);
      const Floats t3 = __builtin_shufflevector(r[2], r[3], 2, 6, 3, 7);
      v[4 * half] = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
      v[4 * half + 1] = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
      v[4 * half + 2] = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
      v[4 * half + 3] = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
    }
  }
}

// One vector of N pixels of a row through the Newton steps: each lane's ray, the cell its point
// lies in and where in it.
template <int N>
struct PixelLanes {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  Ints id;                                 // the splat's nearest cell (NearestCells::cell)
  Ints valid;                              // id names a cell crossed from the front
  Floats start;                            // the splat's estimate of the crossing, camera z
  std::array<Floats, 8> v;                 // v[c][k]: corner c's value in lane k's cell
  Floats first_x{}, first_y{}, first_z{};  // the centre of that cell's first corner
  Floats dx, dy, dz;                       // the ray, voxel units per metre of camera z
  Floats reach;                            // two voxels along the ray, squared, in camera z
  Floats t;                                // the point's camera z
  Floats fx{}, fy{}, fz{};                 // the point in its cell's unit cube
  Floats gx{}, gy{}, gz{};                 // the field's gradient there
  Ints newton, settled{}, unknown{};       // still stepping; on the surface; out of observed space
};

// Row y of every output image to 0 (no surface).
template <typename T>
[[gnu::always_inline]] inline void clear_row(const Solve<T>& s, int y) {
  const int width = s.geometry.camera.width;
  auto clear = [&](auto& image) { std::fill(image.row(y), image.row(y) + width * image.channels(), 0); };
  clear(s.out.depth);
  clear(s.out.vertices);
  clear(s.out.normals);
  if (s.attributes) {
    clear(s.out.log_reflectance);
    clear(s.out.reflectance_weight);
    clear(s.out.stroke_id);
  }
}

// The splat's cells and estimates for pixels x.. of the row at `row` in s.nearest, the cells'
// corners transposed into lanes; false where no lane has a cell.
template <int N, typename T>
[[gnu::always_inline]] inline bool load_nearest_cells(const Solve<T>& s, std::size_t row, int x, PixelLanes<N>& p) {
  std::memcpy(&p.id, s.nearest.cell.data() + row + static_cast<std::size_t>(x), sizeof p.id);
  p.valid = p.id >= 0;  // the row's padding holds -1
  if (!any_lane(p.valid)) return false;
  std::memcpy(&p.start, s.nearest.depth.data() + row + static_cast<std::size_t>(x), sizeof p.start);
  std::array<const float*, N> values;
  for (int k = 0; k < N; ++k) {
    static constexpr std::array<float, 8> kNone{};
    if (!p.valid[k]) {
      values[k] = kNone.data();
      continue;
    }
    const SurfaceCells::Corners& corners = corners_of(s.parts, p.id[k]);
    values[k] = corners.value.data();
    p.first_x[k] = static_cast<float>(corners.first[0]) + 0.5f;
    p.first_y[k] = static_cast<float>(corners.first[1]) + 0.5f;
    p.first_z[k] = static_cast<float>(corners.first[2]) + 0.5f;
  }
  transpose_corners<N>(values, p.v);
  return true;
}

// The rays of pixels x + lane of the row whose ray at x = 0 is row_ray; the steps start at the
// splat's estimates, on the lanes with a cell.
template <int N>
[[gnu::always_inline]] inline void start_rays(const ViewGeometry& geometry, const Eigen::Vector3f& row_ray, int x,
                                              const typename Lanes<N>::Floats& lane, PixelLanes<N>& p) {
  using Floats = typename Lanes<N>::Floats;
  const Floats xs = static_cast<float>(x) + lane;
  p.dx = row_ray.x() + xs * geometry.ray_x.x();
  p.dy = row_ray.y() + xs * geometry.ray_x.y();
  p.dz = row_ray.z() + xs * geometry.ray_x.z();
  p.reach = 4.0f / (p.dx * p.dx + p.dy * p.dy + p.dz * p.dz);
  p.t = p.start;
  p.newton = p.valid;
}

// The points at camera z t in their cells. A stepping lane whose point left its cell loads the
// cell around it, and stops, unknown, where that cell has an unobserved corner.
template <int N, typename T>
[[gnu::always_inline]] inline void locate_in_cells(const Solve<T>& s, BlockCache& blocks, PixelLanes<N>& p) {
  using Ints = typename Lanes<N>::Ints;
  const Eigen::Vector3f& origin = s.geometry.origin;
  p.fx = (origin.x() + p.t * p.dx) - p.first_x;
  p.fy = (origin.y() + p.t * p.dy) - p.first_y;
  p.fz = (origin.z() + p.t * p.dz) - p.first_z;
  const Ints inside =
      (p.fx >= 0.0f) & (p.fx <= 1.0f) & (p.fy >= 0.0f) & (p.fy <= 1.0f) & (p.fz >= 0.0f) & (p.fz <= 1.0f);
  const Ints leaving = p.newton & ~inside;
  for (int k = 0; k < N && any_lane(leaving); ++k) {
    if (!leaving[k]) continue;
    Cell cell;
    locate_cell({origin.x() + p.t[k] * p.dx[k], origin.y() + p.t[k] * p.dy[k], origin.z() + p.t[k] * p.dz[k]}, cell);
    if (!load_cell(s.view, blocks, cell)) {
      p.newton[k] = 0;
      p.unknown[k] = -1;
      continue;
    }
    for (int c = 0; c < 8; ++c) p.v[c][k] = cell.tsdf[c];
    p.first_x[k] = static_cast<float>(cell.first.x()) + 0.5f;
    p.first_y[k] = static_cast<float>(cell.first.y()) + 0.5f;
    p.first_z[k] = static_cast<float>(cell.first.z()) + 0.5f;
    p.fx[k] = cell.fraction.x();
    p.fy[k] = cell.fraction.y();
    p.fz[k] = cell.fraction.z();
  }
}

// The trilinear field at the points, into f.
template <int N>
[[gnu::always_inline]] inline void trilinear_field(const PixelLanes<N>& p, typename Lanes<N>::Floats& f) {
  using Floats = typename Lanes<N>::Floats;
  const std::array<Floats, 8>& v = p.v;
  const Floats x00 = v[0] + p.fx * (v[1] - v[0]), x10 = v[2] + p.fx * (v[3] - v[2]);
  const Floats x01 = v[4] + p.fx * (v[5] - v[4]), x11 = v[6] + p.fx * (v[7] - v[6]);
  const Floats y0 = x00 + p.fy * (x10 - x00), y1 = x01 + p.fy * (x11 - x01);
  f = y0 + p.fz * (y1 - y0);
}

// The trilinear field's gradient at the points (per voxel), into p.gx, p.gy, p.gz.
template <int N>
[[gnu::always_inline]] inline void trilinear_gradient(PixelLanes<N>& p) {
  using Floats = typename Lanes<N>::Floats;
  const std::array<Floats, 8>& v = p.v;
  const Floats d10 = v[1] - v[0], d32 = v[3] - v[2], d54 = v[5] - v[4], d76 = v[7] - v[6];
  const Floats d20 = v[2] - v[0], d31 = v[3] - v[1], d64 = v[6] - v[4], d75 = v[7] - v[5];
  const Floats d40 = v[4] - v[0], d51 = v[5] - v[1], d62 = v[6] - v[2], d73 = v[7] - v[3];
  const Floats gx0 = d10 + p.fy * (d32 - d10), gx1 = d54 + p.fy * (d76 - d54);
  const Floats gy0 = d20 + p.fx * (d31 - d20), gy1 = d64 + p.fx * (d75 - d64);
  const Floats gz0 = d40 + p.fx * (d51 - d40), gz1 = d62 + p.fx * (d73 - d62);
  p.gx = gx0 + p.fz * (gx1 - gx0);
  p.gy = gy0 + p.fz * (gy1 - gy0);
  p.gz = gz0 + p.fy * (gz1 - gz0);
}

// A Newton step on the field f along each stepping lane's ray. A lane stops where the field does
// not fall along its ray or the step would leave two voxels around the start.
template <int N>
[[gnu::always_inline]] inline void newton_step(const typename Lanes<N>::Floats& f, PixelLanes<N>& p) {
  using Floats = typename Lanes<N>::Floats;
  const Floats slope = p.gx * p.dx + p.gy * p.dy + p.gz * p.dz;
  const Floats next = p.t - f / slope;
  const Floats moved = next - p.start;
  p.newton &= (slope < 0.0f) & (moved * moved < p.reach);
  p.t = p.newton ? next : p.t;
}

// Newton steps on every lane until its field is within the tolerance of 0 (settled), it stops,
// or 4 steps were taken; the gradient is left at each lane's last point.
template <int N, typename T>
[[gnu::always_inline]] inline void newton_steps(const Solve<T>& s, BlockCache& blocks, PixelLanes<N>& p) {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  for (int step = 0;; ++step) {
    locate_in_cells(s, blocks, p);
    Floats f;
    trilinear_field(p, f);
    const Ints close = p.newton & (f < s.tolerance) & (f > -s.tolerance);
    p.settled |= close;
    p.newton &= ~close;
    trilinear_gradient(p);
    if (!any_lane(p.newton) || step == 4) break;
    newton_step(f, p);
  }
}

// Pixel px's crossing, where lane k's Newton steps failed: bisection from the splat's estimate in
// its cell. Whether it is a hit (then written).
template <int N, typename T>
[[gnu::always_inline]] inline bool bisect_lane(const Solve<T>& s, BlockCache& blocks, int px, int y,
                                               const PixelLanes<N>& p, int k) {
  const Eigen::Vector3f direction(p.dx[k], p.dy[k], p.dz[k]);
  Cell cell;
  const SurfaceCells::Corners& corners = corners_of(s.parts, p.id[k]);
  cell.first = {corners.first[0], corners.first[1], corners.first[2]};
  cell.tsdf = corners.value;
  float zero = p.start[k];
  if (!bisect_zero(s.view, blocks, s.geometry.origin, direction, 1.0f / direction.norm(), s.tolerance, zero, cell))
    return false;
  return write_hit(s, blocks, px, y, zero, direction, cell, interpolant_gradient(cell));
}

// Writes pixels x.. of row y: the settled lanes' surface points and normals (where the gradient
// does not vanish), the others' by bisect_lane. Returns the hits.
template <int N, typename T>
[[gnu::always_inline]] inline std::int64_t write_lanes(const Solve<T>& s, BlockCache& blocks, int x, int y,
                                                       const PixelLanes<N>& p) {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  const Eigen::Vector3f& origin = s.geometry.origin;
  Floats norm = p.gx * p.gx + p.gy * p.gy + p.gz * p.gz;
  for (int k = 0; k < N; ++k) norm[k] = std::sqrt(norm[k]);
  const Ints surface = p.settled & (norm > 1e-6f);
  const Floats nx = p.gx / norm, ny = p.gy / norm, nz = p.gz / norm;
  const float voxel = s.voxel_size;
  const Floats vx = (origin.x() + p.t * p.dx) * voxel, vy = (origin.y() + p.t * p.dy) * voxel,
               vz = (origin.z() + p.t * p.dz) * voxel;
  std::int64_t hits = 0;
  for (int k = 0; k < N; ++k) {
    if (!p.valid[k] || p.unknown[k]) continue;
    const int px = x + k;
    if (!p.settled[k]) {
      hits += bisect_lane(s, blocks, px, y, p, k);
      continue;
    }
    if (!surface[k]) continue;
    ++hits;
    s.out.depth(px, y) = p.t[k];
    float* vertex = s.out.vertices.pixel(px, y);
    vertex[0] = vx[k];
    vertex[1] = vy[k];
    vertex[2] = vz[k];
    float* normal = s.out.normals.pixel(px, y);
    normal[0] = nx[k];
    normal[1] = ny[k];
    normal[2] = nz[k];
    if (s.attributes) {
      Cell cell;
      cell.first = {static_cast<int>(p.first_x[k] - 0.5f), static_cast<int>(p.first_y[k] - 0.5f),
                    static_cast<int>(p.first_z[k] - 0.5f)};
      cell.fraction = {p.fx[k], p.fy[k], p.fz[k]};
      write_attributes(s, blocks, px, y, cell);
    }
  }
  return hits;
}

// Rows [first, last) of the ray-cast, N pixels at a time: Newton steps along each pixel's ray on
// the trilinear field, from the splatting's estimate in its cell, as vectors (a lane whose step
// leaves its cell loads the next one); a lane whose steps fail or do not settle in 4 is solved
// by bisect_zero. Returns the hits.
template <int N, typename T>
[[gnu::always_inline]] inline std::int64_t solve_rows(const Solve<T>& s, int first, int last) {
  using Floats = typename Lanes<N>::Floats;
  const ViewGeometry& geometry = s.geometry;
  Floats lane;
  intrinsic::detail::lane_indices(lane);
  BlockCache blocks;
  std::int64_t hits = 0;
  for (int y = first; y < last; ++y) {
    clear_row(s, y);
    const Eigen::Vector3f row_ray = geometry.ray_0 + static_cast<float>(y) * geometry.ray_y;
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(s.nearest.stride);
    for (int x = 0; x < geometry.camera.width; x += N) {
      PixelLanes<N> p;
      if (!load_nearest_cells(s, row, x, p)) continue;
      start_rays(geometry, row_ray, x, lane, p);
      newton_steps(s, blocks, p);
      hits += write_lanes(s, blocks, x, y, p);
    }
  }
  return hits;
}

template <typename T>
std::int64_t solve_rows_baseline(const Solve<T>& s, int first, int last) {
  return solve_rows<4>(s, first, last);
}
template <typename T>
INTRINSIC_TARGET_AVX2 std::int64_t solve_rows_avx2(const Solve<T>& s, int first, int last) {
  return solve_rows<8>(s, first, last);
}

}  // namespace

template <typename T>
std::int64_t solve_rays(const Solve<T>& s) {
  const auto rows = use_avx2() ? &solve_rows_avx2<T> : &solve_rows_baseline<T>;
  return parallel_reduce(
      s.geometry.camera.height, std::int64_t{0},
      [&](std::int64_t first, std::int64_t last) { return rows(s, static_cast<int>(first), static_cast<int>(last)); },
      [](std::int64_t a, std::int64_t b) { return a + b; }, 4);
}

template std::int64_t solve_rays(const Solve<std::int16_t>&);
template std::int64_t solve_rays(const Solve<float>&);

}  // namespace intrinsic::volume::detail
