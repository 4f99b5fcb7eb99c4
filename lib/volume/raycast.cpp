#include "intrinsic/volume/raycast.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

using intrinsic::detail::Lanes;
using intrinsic::detail::use_avx2;

constexpr float kInfinity = std::numeric_limits<float>::infinity();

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
std::int32_t cell_name(std::size_t part, std::size_t index) {
  return static_cast<std::int32_t>((part << kIndexBits) | index);
}

constexpr int kPadded = kBlockSide + 1;  // a block's voxels and the first layer of its + neighbours

// Appends block b's surface cells. The cells on the block's + faces have corners in the
// neighbouring blocks.
template <typename T>
void add_surface_cells(const detail::GridView<T>& view, const TsdfVolume& volume, std::int64_t b, SurfaceCells& out) {
  const Eigen::Vector3i block = volume.block_coordinates(b);
  std::array<std::int64_t, 8> blocks{};  // this block and its + neighbours, by corner_offset
  for (int c = 0; c < 8; ++c)
    blocks[static_cast<std::size_t>(c)] = c == 0 ? b : volume.find_block(block + detail::corner_offset(c));
  // The voxel at padded coordinates (x, y, z), 0..8 each.
  auto voxel_index = [&](int x, int y, int z) -> std::int64_t {
    const std::int64_t owner = blocks[static_cast<std::size_t>((x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2))];
    return owner < 0 ? -1 : owner * kBlockVoxels + TsdfVolume::local_index({x, y, z});
  };
  // Bit x of row (y, z): voxel (x, y, z) is observed with tsdf > 0 (positive) or <= 0 (negative).
  std::array<std::uint16_t, kPadded * kPadded> positive{}, negative{};
  // The classes of `count` voxels from voxel i of a block by detail::observed's rule, with its
  // min_weight test taken out of the loop so that the compiler vectorises it; their bits are
  // gathered 8 at a time by a multiplication (bit i of the top byte collects byte i's low bit).
  auto add_rows = [&](std::int64_t owner, int i, int count, int row) {
    if (owner < 0) return;
    std::array<std::uint8_t, kBlockVoxels> classes;
    const T* tsdf = view.tsdf + owner * kBlockVoxels + i;
    if (view.min_weight <= 1) {
      for (int k = 0; k < count; ++k)
        classes[static_cast<std::size_t>(k)] = tsdf[k] > T{} ? 1 : (tsdf[k] != detail::kUnobserved<T> ? 2 : 0);
    } else {
      const std::uint8_t* weight = view.weight + owner * kBlockVoxels + i;
      for (int k = 0; k < count; ++k)
        classes[static_cast<std::size_t>(k)] = weight[k] >= view.min_weight ? (tsdf[k] > T{} ? 1 : 2) : 0;
    }
    constexpr std::uint64_t kLowBits = 0x0101010101010101ull, kGather = 0x0102040810204080ull;
    for (int r = 0; r < count / kBlockSide; ++r) {
      std::uint64_t packed;
      std::memcpy(&packed, classes.data() + r * kBlockSide, sizeof packed);
      const auto at = static_cast<std::size_t>(row + r);
      positive[at] = static_cast<std::uint16_t>(((packed & kLowBits) * kGather) >> 56);
      negative[at] = static_cast<std::uint16_t>((((packed >> 1) & kLowBits) * kGather) >> 56);
    }
  };
  // This block's rows (y, z), then the first row or slice of its + neighbours in y and z.
  constexpr int kSlice = kBlockSide * kBlockSide;
  for (int z = 0; z < kBlockSide; ++z) add_rows(b, z * kSlice, kSlice, z * kPadded);
  for (int z = 0; z < kBlockSide; ++z) add_rows(blocks[2], z * kSlice, kBlockSide, z * kPadded + kBlockSide);
  add_rows(blocks[4], 0, kSlice, kBlockSide * kPadded);
  add_rows(blocks[6], 0, kBlockSide, kBlockSide * kPadded + kBlockSide);
  // Bit 8 of every row: the first layer of the + neighbours in x, one voxel at a time.
  for (int z = 0; z < kPadded; ++z)
    for (int y = 0; y < kPadded; ++y) {
      const std::int64_t i = voxel_index(kBlockSide, y, z);
      if (i < 0 || !detail::observed(view, static_cast<std::size_t>(i))) continue;
      const auto at = static_cast<std::size_t>(z * kPadded + y);
      (view.tsdf[i] > T{} ? positive : negative)[at] |= std::uint16_t{1} << kBlockSide;
    }
  for (int z = 0; z < kBlockSide; ++z)
    for (int y = 0; y < kBlockSide; ++y) {
      // The 4 rows holding the corners of the cells (·, y, z); a cell's corners are bits x, x+1.
      unsigned all_observed = 0xFF, any_positive = 0, any_negative = 0;
      for (int r = 0; r < 4; ++r) {
        const auto row = static_cast<std::size_t>((z + (r >> 1)) * kPadded + y + (r & 1));
        const unsigned pos = positive[row], neg = negative[row], obs = pos | neg;
        all_observed &= obs & (obs >> 1);
        any_positive |= pos | (pos >> 1);
        any_negative |= neg | (neg >> 1);
      }
      for (unsigned cells = all_observed & any_positive & any_negative & 0xFFu; cells; cells &= cells - 1) {
        const int x = std::countr_zero(cells);
        const Eigen::Vector3i first = block * kBlockSide + Eigen::Vector3i(x, y, z);
        SurfaceCells::Corners& corners = out.corners.emplace_back();
        corners.first = {first.x(), first.y(), first.z(), 0};
        if (x < kBlockSide - 1 && y < kBlockSide - 1 && z < kBlockSide - 1) {  // all corners in this block
          static constexpr std::array<int, 8> kStep = {0, 1, 8, 9, 64, 65, 72, 73};
          const std::size_t base = static_cast<std::size_t>(b * kBlockVoxels + TsdfVolume::local_index({x, y, z}));
          for (int c = 0; c < 8; ++c) corners.value[c] = detail::decode(view.tsdf[base + kStep[c]]);
        } else {
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3i corner = Eigen::Vector3i(x, y, z) + detail::corner_offset(c);
            corners.value[c] = detail::decode(view.tsdf[voxel_index(corner.x(), corner.y(), corner.z())]);
          }
        }
      }
    }
}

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
  for (int c = 0; c < 8; ++c) offset[c] = geometry.camera_from_voxel * (size * detail::corner_offset(c).cast<float>());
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

// The surface cells in view, by parts.
template <typename T>
void surface_cells(const detail::GridView<T>& view, const TsdfVolume& volume, const ViewGeometry& geometry,
                   std::vector<SurfaceCells>& parts) {
  parts.resize(static_cast<std::size_t>((volume.block_count() + kBlocksPerPart - 1) / kBlocksPerPart));
  parallel_for(
      static_cast<std::int64_t>(parts.size()),
      [&](std::int64_t first, std::int64_t last) {
        std::vector<std::array<std::int32_t, 4>> low;
        std::vector<Footprint> footprints;
        for (std::int64_t k = first; k < last; ++k) {
          // The part's blocks whose cells may project into the view: a block's cells span its voxel
          // centres and the first layer of its + neighbours'.
          const std::int64_t begin = k * kBlocksPerPart, end = std::min(volume.block_count(), begin + kBlocksPerPart);
          low.clear();
          for (std::int64_t b = begin; b < end; ++b) {
            const Eigen::Vector3i voxel = volume.block_coordinates(b) * kBlockSide;
            low.push_back({voxel.x(), voxel.y(), voxel.z(), 0});
          }
          footprints.resize(low.size());
          (use_avx2() ? &block_footprints_avx2 : &block_footprints_baseline)(geometry, low, footprints);
          SurfaceCells& part = parts[static_cast<std::size_t>(k)];
          part.corners.clear();
          for (std::int64_t b = begin; b < end; ++b)
            if (!footprints[static_cast<std::size_t>(b - begin)].empty()) add_surface_cells(view, volume, b, part);
          part.finish(geometry);
        }
      },
      1);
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

}  // namespace

struct RaycastWorkspace::Buffers {
  std::vector<SurfaceCells> parts;
  NearestCells nearest;
};

namespace {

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

// The trilinear field's zero on the ray origin + t direction near t (camera z), where Newton
// steps failed, starting in `cell` (first corner and corners' values set): a bracket of a sign
// change found in half-voxel steps around t, then bisected. On success t is the zero and `cell`
// the cell it lies in, with its fraction; false where no crossing is found or a cell needed has
// an unobserved corner.
template <typename T>
bool bisect_zero(const detail::GridView<T>& view, detail::BlockCache& blocks, const Eigen::Vector3f& origin,
                 const Eigen::Vector3f& direction, float voxel_step, float tolerance, float& t, detail::Cell& cell) {
  // The field at z into f; false where unobserved.
  auto value_at = [&](float z, float& f) {
    const Eigen::Vector3f q = origin + z * direction;
    const Eigen::Vector3f fraction = q.array() - 0.5f - cell.first.cast<float>().array();
    if (fraction.minCoeff() >= 0.0f && fraction.maxCoeff() <= 1.0f)
      cell.fraction = fraction;
    else if (!detail::gather_cell(view, blocks, q, cell))
      return false;
    f = detail::interpolate(cell);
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

const SurfaceCells::Corners& corners_of(const std::vector<SurfaceCells>& parts, std::int32_t name) {
  const auto part = static_cast<std::size_t>(name >> kIndexBits);
  return parts[part].corners[static_cast<std::size_t>(name & ((1 << kIndexBits) - 1))];
}

// What a ray-cast writes, and what it needs to solve a pixel's crossing.
template <typename T>
struct Solve {
  const detail::GridView<T>& view;
  const ViewGeometry& geometry;
  const std::vector<SurfaceCells>& parts;
  const NearestCells& nearest;
  float voxel_size;
  float tolerance;  // of the field at a crossing, in TSDF units
  bool attributes;
  RaycastResult& out;
};

// Writes the attributes of pixel (x, y)'s surface point, in `cell` (first corner and fraction set).
template <typename T>
void write_attributes(const Solve<T>& s, detail::BlockCache& blocks, int x, int y, detail::Cell& cell) {
  if (!detail::cell_indices(*s.view.hash, blocks, cell)) return;
  VoxelSample sample;
  detail::interpolate_attributes(s.view, cell, sample);
  Eigen::Map<Eigen::Vector3f>(s.out.log_reflectance.pixel(x, y)) = sample.log_reflectance;
  s.out.reflectance_weight(x, y) = sample.reflectance_weight;
  s.out.stroke_id(x, y) = sample.stroke_id;
}

// Writes the surface point of pixel (x, y): the zero at camera z t on its ray, in `cell` (first
// corner, values and fraction set), with the field's gradient there; false where the gradient
// vanishes (no normal, no hit).
template <typename T>
bool write_hit(const Solve<T>& s, detail::BlockCache& blocks, int x, int y, float t, const Eigen::Vector3f& direction,
               detail::Cell& cell, const Eigen::Vector3f& gradient) {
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
  using Ints = typename Lanes<N>::Ints;
  if constexpr (N == 8) {
    std::array<Floats, 8> r;
    for (int k = 0; k < 8; ++k) std::memcpy(&r[k], values[k], sizeof(Floats));
    std::array<Floats, 8> t, u;
    for (int k = 0; k < 8; k += 2) {  // pairs of rows, interleaved within each half
      t[k] = __builtin_shuffle(r[k], r[k + 1], Ints{0, 8, 1, 9, 4, 12, 5, 13});
      t[k + 1] = __builtin_shuffle(r[k], r[k + 1], Ints{2, 10, 3, 11, 6, 14, 7, 15});
    }
    for (int k = 0; k < 8; k += 4)  // quadruples of rows
      for (int h = 0; h < 2; ++h) {
        u[k + 2 * h] = __builtin_shuffle(t[k + h], t[k + h + 2], Ints{0, 1, 8, 9, 4, 5, 12, 13});
        u[k + 2 * h + 1] = __builtin_shuffle(t[k + h], t[k + h + 2], Ints{2, 3, 10, 11, 6, 7, 14, 15});
      }
    for (int c = 0; c < 4; ++c) {  // the halves: corners c and c + 4
      v[c] = __builtin_shuffle(u[c], u[c + 4], Ints{0, 1, 2, 3, 8, 9, 10, 11});
      v[c + 4] = __builtin_shuffle(u[c], u[c + 4], Ints{4, 5, 6, 7, 12, 13, 14, 15});
    }
  } else {
    static_assert(N == 4);
    for (int half = 0; half < 2; ++half) {
      std::array<Floats, 4> r;
      for (int k = 0; k < 4; ++k) std::memcpy(&r[k], values[k] + 4 * half, sizeof(Floats));
      const Floats t0 = __builtin_shuffle(r[0], r[1], Ints{0, 4, 1, 5});
      const Floats t1 = __builtin_shuffle(r[0], r[1], Ints{2, 6, 3, 7});
      const Floats t2 = __builtin_shuffle(r[2], r[3], Ints{0, 4, 1, 5});
      const Floats t3 = __builtin_shuffle(r[2], r[3], Ints{2, 6, 3, 7});
      v[4 * half] = __builtin_shuffle(t0, t2, Ints{0, 1, 4, 5});
      v[4 * half + 1] = __builtin_shuffle(t0, t2, Ints{2, 3, 6, 7});
      v[4 * half + 2] = __builtin_shuffle(t1, t3, Ints{0, 1, 4, 5});
      v[4 * half + 3] = __builtin_shuffle(t1, t3, Ints{2, 3, 6, 7});
    }
  }
}

// Rows [first, last) of the ray-cast, N pixels at a time: Newton steps along each pixel's ray on
// the trilinear field, from the splatting's estimate in its cell, as vectors (a lane whose step
// leaves its cell loads the next one); a lane whose steps fail or do not settle in 4 is solved
// by bisect_zero. Returns the hits.
template <int N, typename T>
[[gnu::always_inline]] inline std::int64_t solve_rows(const Solve<T>& s, int first, int last) {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  const ViewGeometry& geometry = s.geometry;
  const int width = geometry.camera.width;
  Floats lane;
  intrinsic::detail::lane_indices(lane);
  detail::BlockCache blocks;
  std::int64_t hits = 0;
  for (int y = first; y < last; ++y) {
    auto clear_row = [&](auto& image) { std::fill(image.row(y), image.row(y) + width * image.channels(), 0); };
    clear_row(s.out.depth);
    clear_row(s.out.vertices);
    clear_row(s.out.normals);
    if (s.attributes) {
      clear_row(s.out.log_reflectance);
      clear_row(s.out.reflectance_weight);
      clear_row(s.out.stroke_id);
    }
    const Eigen::Vector3f row_ray = geometry.ray_0 + static_cast<float>(y) * geometry.ray_y;
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(s.nearest.stride);
    for (int x = 0; x < width; x += N) {
      Ints id;
      std::memcpy(&id, s.nearest.cell.data() + row + static_cast<std::size_t>(x), sizeof id);
      const Ints valid = id >= 0;  // the row's padding holds -1
      if (!any_lane(valid)) continue;
      Floats start;
      std::memcpy(&start, s.nearest.depth.data() + row + static_cast<std::size_t>(x), sizeof start);
      std::array<const float*, N> values;
      Floats first_x{}, first_y{}, first_z{};
      for (int k = 0; k < N; ++k) {
        static constexpr std::array<float, 8> kNone{};
        if (!valid[k]) {
          values[k] = kNone.data();
          continue;
        }
        const SurfaceCells::Corners& corners = corners_of(s.parts, id[k]);
        values[k] = corners.value.data();
        first_x[k] = static_cast<float>(corners.first[0]) + 0.5f;
        first_y[k] = static_cast<float>(corners.first[1]) + 0.5f;
        first_z[k] = static_cast<float>(corners.first[2]) + 0.5f;
      }
      std::array<Floats, 8> v;
      transpose_corners<N>(values, v);
      const Floats xs = static_cast<float>(x) + lane;
      const Floats dx = row_ray.x() + xs * geometry.ray_x.x(), dy = row_ray.y() + xs * geometry.ray_x.y(),
                   dz = row_ray.z() + xs * geometry.ray_x.z();
      // Two voxels along the ray, squared, in camera z.
      const Floats reach = 4.0f / (dx * dx + dy * dy + dz * dz);
      Floats t = start, fx{}, fy{}, fz{}, gx{}, gy{}, gz{};
      Ints newton = valid, settled{}, unknown{};
      for (int step = 0;; ++step) {
        fx = (geometry.origin.x() + t * dx) - first_x;
        fy = (geometry.origin.y() + t * dy) - first_y;
        fz = (geometry.origin.z() + t * dz) - first_z;
        // Lanes whose point left its cell load the cell around it.
        const Ints inside = (fx >= 0.0f) & (fx <= 1.0f) & (fy >= 0.0f) & (fy <= 1.0f) & (fz >= 0.0f) & (fz <= 1.0f);
        const Ints leaving = newton & ~inside;
        for (int k = 0; k < N && any_lane(leaving); ++k) {
          if (!leaving[k]) continue;
          detail::Cell cell;
          detail::locate_cell({geometry.origin.x() + t[k] * dx[k], geometry.origin.y() + t[k] * dy[k],
                               geometry.origin.z() + t[k] * dz[k]},
                              cell);
          if (!detail::load_cell(s.view, blocks, cell)) {
            newton[k] = 0;
            unknown[k] = -1;
            continue;
          }
          for (int c = 0; c < 8; ++c) v[c][k] = cell.tsdf[c];
          first_x[k] = static_cast<float>(cell.first.x()) + 0.5f;
          first_y[k] = static_cast<float>(cell.first.y()) + 0.5f;
          first_z[k] = static_cast<float>(cell.first.z()) + 0.5f;
          fx[k] = cell.fraction.x();
          fy[k] = cell.fraction.y();
          fz[k] = cell.fraction.z();
        }
        const Floats x00 = v[0] + fx * (v[1] - v[0]), x10 = v[2] + fx * (v[3] - v[2]);
        const Floats x01 = v[4] + fx * (v[5] - v[4]), x11 = v[6] + fx * (v[7] - v[6]);
        const Floats y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
        const Floats f = y0 + fz * (y1 - y0);
        const Ints close = newton & (f < s.tolerance) & (f > -s.tolerance);
        settled |= close;
        newton &= ~close;
        const Floats d10 = v[1] - v[0], d32 = v[3] - v[2], d54 = v[5] - v[4], d76 = v[7] - v[6];
        const Floats d20 = v[2] - v[0], d31 = v[3] - v[1], d64 = v[6] - v[4], d75 = v[7] - v[5];
        const Floats d40 = v[4] - v[0], d51 = v[5] - v[1], d62 = v[6] - v[2], d73 = v[7] - v[3];
        const Floats gx0 = d10 + fy * (d32 - d10), gx1 = d54 + fy * (d76 - d54);
        const Floats gy0 = d20 + fx * (d31 - d20), gy1 = d64 + fx * (d75 - d64);
        const Floats gz0 = d40 + fx * (d51 - d40), gz1 = d62 + fx * (d73 - d62);
        gx = gx0 + fz * (gx1 - gx0);
        gy = gy0 + fz * (gy1 - gy0);
        gz = gz0 + fy * (gz1 - gz0);
        if (!any_lane(newton) || step == 4) break;
        const Floats slope = gx * dx + gy * dy + gz * dz;
        const Floats next = t - f / slope;
        const Floats moved = next - start;
        newton &= (slope < 0.0f) & (moved * moved < reach);
        t = newton ? next : t;
      }
      // The settled lanes' surface points and normals.
      Floats norm = gx * gx + gy * gy + gz * gz;
      for (int k = 0; k < N; ++k) norm[k] = std::sqrt(norm[k]);
      const Ints surface = settled & (norm > 1e-6f);
      const Floats nx = gx / norm, ny = gy / norm, nz = gz / norm;
      const float voxel = s.voxel_size;
      const Floats vx = (geometry.origin.x() + t * dx) * voxel, vy = (geometry.origin.y() + t * dy) * voxel,
                   vz = (geometry.origin.z() + t * dz) * voxel;
      for (int k = 0; k < N; ++k) {
        if (!valid[k] || unknown[k]) continue;
        const int px = x + k;
        if (settled[k]) {
          if (!surface[k]) continue;
          ++hits;
          s.out.depth(px, y) = t[k];
          float* vertex = s.out.vertices.pixel(px, y);
          vertex[0] = vx[k];
          vertex[1] = vy[k];
          vertex[2] = vz[k];
          float* normal = s.out.normals.pixel(px, y);
          normal[0] = nx[k];
          normal[1] = ny[k];
          normal[2] = nz[k];
          if (s.attributes) {
            detail::Cell cell;
            cell.first = {static_cast<int>(first_x[k] - 0.5f), static_cast<int>(first_y[k] - 0.5f),
                          static_cast<int>(first_z[k] - 0.5f)};
            cell.fraction = {fx[k], fy[k], fz[k]};
            write_attributes(s, blocks, px, y, cell);
          }
          continue;
        }
        const Eigen::Vector3f direction(dx[k], dy[k], dz[k]);
        detail::Cell cell;
        // Not settled: bisection from the start.
        const SurfaceCells::Corners& corners = corners_of(s.parts, id[k]);
        cell.first = {corners.first[0], corners.first[1], corners.first[2]};
        cell.tsdf = corners.value;
        float zero = start[k];
        if (bisect_zero(s.view, blocks, geometry.origin, direction, 1.0f / direction.norm(), s.tolerance, zero, cell))
          hits += write_hit(s, blocks, px, y, zero, direction, cell, detail::interpolant_gradient(cell));
      }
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

template <typename T>
std::int64_t cast_rays(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
                       const Rigid3f& world_from_camera, const RaycastOptions& options, bool attributes,
                       RaycastResult& out) {
  const ViewGeometry geometry(volume, camera, world_from_camera, options);
  RaycastWorkspace::Buffers& buffers = out.workspace.buffers();
  surface_cells(view, volume, geometry, buffers.parts);
  nearest_cells(geometry, buffers.parts, buffers.nearest);
  const float truncation_voxels = volume.options().truncation / volume.voxel_size();
  const float tolerance = 0.01f / truncation_voxels;  // 1% of a voxel, in TSDF units
  const Solve<T> solve{view, geometry, buffers.parts, buffers.nearest, volume.voxel_size(), tolerance, attributes, out};
  const auto rows = use_avx2() ? &solve_rows_avx2<T> : &solve_rows_baseline<T>;
  return parallel_reduce(
      camera.height, std::int64_t{0},
      [&](std::int64_t first, std::int64_t last) {
        return rows(solve, static_cast<int>(first), static_cast<int>(last));
      },
      [](std::int64_t a, std::int64_t b) { return a + b; }, 4);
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
  out.milliseconds = ms_since(start);
}

RaycastResult raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                      const RaycastOptions& options) {
  RaycastResult out;
  raycast(volume, camera, world_from_camera, options, out);
  return out;
}

}  // namespace intrinsic::volume
