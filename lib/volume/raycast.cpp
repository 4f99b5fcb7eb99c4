#include "intrinsic/volume/raycast.hpp"

#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "voxel_kernels.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace intrinsic::volume {
namespace {

using intrinsic::detail::floor_lanes;
using intrinsic::detail::Lanes;
using intrinsic::detail::use_avx2;

// Per pixel, the camera-z interval where a ray can meet the surface. A hit lies in a surface
// cell: 8 observed voxel centres around it with both signs among them (the trilinear field
// has no other zeros). Each block's surface cells are boxed per octant (4x4x4 cells), and the
// boxes' projections rasterised with the depth where each pixel's ray enters the box; rays start
// at the nearest entry over their pixel.
class RangeImage {
 public:
  template <typename T>
  RangeImage(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
             const Rigid3f& camera_from_world, const RaycastOptions& options)
      : width_(camera.width),
        inverse_near_(static_cast<std::size_t>(camera.width) * camera.height, 0.0f),
        far_(inverse_near_.size(), 0.0f) {
    // The boxes' projected bounding rectangles, each chunk of blocks listing its own, then
    // rasterised by bands of rows, each band by one task, so that no two tasks write the same
    // pixel. Blocks whose cells cannot project into the image are not searched for surface cells.
    const ViewGeometry geometry(camera, camera_from_world);
    const std::int64_t chunk = chunk_size(volume.block_count(), 0);
    std::vector<std::vector<Footprint>> footprints(static_cast<std::size_t>((volume.block_count() + chunk - 1) / chunk));
    parallel_for(
        static_cast<std::int64_t>(footprints.size()),
        [&](std::int64_t first_chunk, std::int64_t last_chunk) {
          for (std::int64_t k = first_chunk; k < last_chunk; ++k) {
            std::vector<Footprint>& listed = footprints[static_cast<std::size_t>(k)];
            for (std::int64_t b = k * chunk; b < std::min(volume.block_count(), (k + 1) * chunk); ++b) {
              // The block's cells span its voxel centres and the first layer of its + neighbours'.
              const Eigen::Vector3f block_cells = (volume.block_coordinates(b) * kBlockSide).cast<float>().array() + 0.5f;
              if (project(block_cells * volume.voxel_size(), Eigen::Vector3f::Constant(kBlockSide * volume.voxel_size()),
                          geometry, camera, options)
                      .empty())
                continue;
              const std::array<CellBox, kBoxesPerBlock> boxes = surface_cells(view, volume, b);
              for (const CellBox& box : boxes) {
                if (box.high.x() < 0) continue;
                // Cell (x, y, z) spans the voxel centres (x, y, z) + 0.5 to + 1.5.
                const Eigen::Vector3f low = block_cells + box.low.cast<float>();
                const Footprint f = project(low * volume.voxel_size(),
                                            (box.high - box.low + Eigen::Vector3i::Ones()).cast<float>() * volume.voxel_size(),
                                            geometry, camera, options);
                if (!f.empty()) listed.push_back(f);
              }
            }
          }
        },
        1);
    constexpr int kBand = 16;
    parallel_for(
        (camera.height + kBand - 1) / kBand,
        [&](std::int64_t first, std::int64_t last) {
          const int y_begin = static_cast<int>(first) * kBand;
          const int y_end = std::min(camera.height, static_cast<int>(last) * kBand);
          for (const std::vector<Footprint>& listed : footprints)
            for (const Footprint& f : listed) {
              if (f.y1 < y_begin || f.y0 >= y_end) continue;
              for (int y = std::max(f.y0, y_begin); y <= std::min(f.y1, y_end - 1); ++y) {
                float* inverse_near = &inverse_near_[static_cast<std::size_t>(y) * width_];
                float* far = &far_[static_cast<std::size_t>(y) * width_];
                const float fy = static_cast<float>(y);
                const std::array<float, 3> row_offset = {f.face_y[0] * fy + f.face_1[0], f.face_y[1] * fy + f.face_1[1],
                                                         f.face_y[2] * fy + f.face_1[2]};
                for (int x = f.x0; x <= f.x1; ++x) {
                  const float fx = static_cast<float>(x);
                  const float w = std::min(std::min(f.face_x[0] * fx + row_offset[0], f.face_x[1] * fx + row_offset[1]),
                                           f.face_x[2] * fx + row_offset[2]);
                  // In inverse depths: the entry is no nearer than the box's nearest corner.
                  const float inverse_entry = std::min(f.inverse_z_min, w > 0.0f ? w : kInfinity);
                  inverse_near[x] = std::max(inverse_near[x], inverse_entry);
                  far[x] = std::max(far[x], f.z_max);
                }
              }
            }
        },
        1);
  }

  // The interval for pixel (x, y); empty (near > far) when no box projects there.
  std::pair<float, float> range(int x, int y) const {
    const auto i = static_cast<std::size_t>(y) * width_ + static_cast<std::size_t>(x);
    return {1.0f / inverse_near_[i], far_[i]};
  }
  // Row y of the intervals' near ends as 1 / depth (0: none), and of their far ends.
  const float* inverse_near_row(int y) const { return &inverse_near_[static_cast<std::size_t>(y) * width_]; }
  const float* far_row(int y) const { return &far_[static_cast<std::size_t>(y) * width_]; }

 private:
  static constexpr int kBoxSide = 4;  // cells per side of a box
  static constexpr int kBoxesPerSide = kBlockSide / kBoxSide;
  static constexpr int kBoxesPerBlock = kBoxesPerSide * kBoxesPerSide * kBoxesPerSide;
  static constexpr int kPadded = kBlockSide + 1;  // a block's voxels and the first layer of its + neighbours

  struct Footprint {
    int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // pixel rectangle, empty when x0 > x1
    float z_min = 0.0f, z_max = 0.0f;
    float inverse_z_min = 0.0f;  // 1 / z_min, +inf when the box reaches the camera plane
    // Where the ray of pixel (x, y) enters the box (slab method): at the deepest of its hits
    // with the box's camera-facing face planes. The inverse depth of a plane hit is affine in
    // the pixel, face_x[a] x + face_y[a] y + face_1[a] for axis a (+inf where the camera lies
    // between the axis' faces), so the entry depth is 1 / the minimum over the axes.
    std::array<float, 3> face_x{}, face_y{}, face_1{};

    bool empty() const { return x0 > x1 || y0 > y1; }
  };
  // Cells by their first (lowest) corner in block-local coordinates; empty when high.x() < 0.
  struct CellBox {
    Eigen::Vector3i low = Eigen::Vector3i::Constant(kBlockSide);
    Eigen::Vector3i high = Eigen::Vector3i::Constant(-1);
  };

  // The boxes of block b's surface cells, one per kBoxSide^3 part of the block (part index
  // x + kBoxesPerSide (y + kBoxesPerSide z) over the parts' positions).
  // The cells on the block's + faces have corners in the neighbouring blocks.
  template <typename T>
  static std::array<CellBox, kBoxesPerBlock> surface_cells(const detail::GridView<T>& view, const TsdfVolume& volume,
                                                     std::int64_t b) {
    std::array<std::int64_t, 8> blocks{};  // this block and its + neighbours, by corner_offset
    for (int c = 0; c < 8; ++c)
      blocks[static_cast<std::size_t>(c)] =
          c == 0 ? b : volume.find_block(volume.block_coordinates(b) + detail::corner_offset(c));
    // Voxel class: bit 0 observed with tsdf > 0, bit 1 observed with tsdf <= 0.
    auto classify = [&](std::size_t i) -> std::uint8_t {
      return detail::observed(view, i) ? (view.tsdf[i] > T{} ? 1 : 2) : 0;
    };
    // This block's classes in one pass: classify's rule (detail::observed's) with its min_weight
    // test taken out of the loop, so that the compiler vectorises it (measured: 13 M fewer
    // instructions per 7-Scenes frame than calling classify per voxel).
    std::array<std::uint8_t, kBlockVoxels> classes;
    const T* tsdf = view.tsdf + b * kBlockVoxels;
    if (view.min_weight <= 1) {
      for (int i = 0; i < kBlockVoxels; ++i)
        classes[static_cast<std::size_t>(i)] = tsdf[i] > T{} ? 1 : (tsdf[i] != detail::kUnobserved<T> ? 2 : 0);
    } else {
      const std::uint8_t* weight = view.weight + b * kBlockVoxels;
      for (int i = 0; i < kBlockVoxels; ++i)
        classes[static_cast<std::size_t>(i)] = weight[i] >= view.min_weight ? (tsdf[i] > T{} ? 1 : 2) : 0;
    }
    // Bit x of row (y, z): the class bits of voxel (x, y, z).
    std::array<std::uint16_t, kPadded * kPadded> positive{}, negative{};
    // This block's rows, 8 class bytes at a time, their bits gathered by a multiplication (bit i
    // of the top byte collects byte i's low bit).
    constexpr std::uint64_t kLowBits = 0x0101010101010101ull, kGather = 0x0102040810204080ull;
    for (int z = 0; z < kBlockSide; ++z)
      for (int y = 0; y < kBlockSide; ++y) {
        std::uint64_t packed;
        std::memcpy(&packed, classes.data() + (y + z * kBlockSide) * kBlockSide, sizeof packed);
        positive[static_cast<std::size_t>(z * kPadded + y)] = static_cast<std::uint16_t>(((packed & kLowBits) * kGather) >> 56);
        negative[static_cast<std::size_t>(z * kPadded + y)] = static_cast<std::uint16_t>((((packed >> 1) & kLowBits) * kGather) >> 56);
      }
    // The first layer of the + neighbours: x = 8 of every row, and the rows y = 8 and z = 8.
    auto add_neighbour_voxel = [&](int x, int y, int z) {
      const std::int64_t block = blocks[static_cast<std::size_t>((x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2))];
      if (block < 0) return;
      const std::uint8_t c = classify(static_cast<std::size_t>(block * kBlockVoxels + TsdfVolume::local_index({x, y, z})));
      positive[static_cast<std::size_t>(z * kPadded + y)] |= static_cast<std::uint16_t>((c & 1u) << x);
      negative[static_cast<std::size_t>(z * kPadded + y)] |= static_cast<std::uint16_t>((c >> 1) << x);
    };
    for (int z = 0; z < kPadded; ++z)
      for (int y = 0; y < kPadded; ++y) {
        if (y < kBlockSide && z < kBlockSide) {
          add_neighbour_voxel(kBlockSide, y, z);
          continue;
        }
        for (int x = 0; x < kPadded; ++x) add_neighbour_voxel(x, y, z);
      }
    std::array<CellBox, kBoxesPerBlock> boxes;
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
        const unsigned cells = all_observed & any_positive & any_negative & 0xFFu;
        for (int part = 0; part < kBoxesPerSide; ++part) {
          const unsigned bits = (cells >> (kBoxSide * part)) & ((1u << kBoxSide) - 1u);
          if (!bits) continue;
          CellBox& box = boxes[static_cast<std::size_t>(part + kBoxesPerSide * (y / kBoxSide + kBoxesPerSide * (z / kBoxSide)))];
          const int x_low = kBoxSide * part + std::countr_zero(bits), x_high = kBoxSide * part + 31 - std::countl_zero(bits);
          box.low = box.low.cwiseMin(Eigen::Vector3i(x_low, y, z));
          box.high = box.high.cwiseMax(Eigen::Vector3i(x_high, y, z));
        }
      }
    return boxes;
  }

  // What project() needs of the view, the same for every box.
  struct ViewGeometry {
    ViewGeometry(const PinholeCamera& camera, const Rigid3f& pose)
        : camera_from_world(pose),
          centre(pose.inverse().translation()),
          ray_0(camera.ray(0.0f, 0.0f)),
          ray_x(camera.ray(1.0f, 0.0f) - ray_0),
          ray_y(camera.ray(0.0f, 1.0f) - ray_0) {}
    Rigid3f camera_from_world;
    Eigen::Vector3f centre;              // of the camera, world
    Eigen::Vector3f ray_0, ray_x, ray_y;  // camera.ray(x, y) = ray_0 + x ray_x + y ray_y
  };

  // The footprint of the box [origin, origin + size] (metres, world).
  static Footprint project(const Eigen::Vector3f& origin, const Eigen::Vector3f& size, const ViewGeometry& view,
                           const PinholeCamera& camera, const RaycastOptions& options) {
    const Rigid3f& camera_from_world = view.camera_from_world;
    Footprint f;
    float z_min = std::numeric_limits<float>::infinity(), z_max = -z_min;
    float u_min = z_min, u_max = -z_min, v_min = z_min, v_max = -z_min;
    bool straddles = false;  // a corner at or behind the camera plane
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3f p = camera_from_world * (origin + detail::corner_offset(c).cast<float>().cwiseProduct(size));
      z_min = std::min(z_min, p.z());
      z_max = std::max(z_max, p.z());
      if (p.z() < 1e-3f) {
        straddles = true;
        continue;
      }
      const Eigen::Vector2f pixel = camera.project(p);
      u_min = std::min(u_min, pixel.x());
      u_max = std::max(u_max, pixel.x());
      v_min = std::min(v_min, pixel.y());
      v_max = std::max(v_max, pixel.y());
    }
    if (z_max < options.min_depth || z_min > options.max_depth) return f;
    f.z_min = z_min;
    f.z_max = z_max;
    f.inverse_z_min = z_min > 0.0f ? 1.0f / z_min : kInfinity;
    const Eigen::Vector3f& centre = view.centre;
    for (int a = 0; a < 3; ++a) {
      f.face_1[static_cast<std::size_t>(a)] = kInfinity;
      if (straddles || (centre[a] >= origin[a] && centre[a] <= origin[a] + size[a])) continue;
      const float face = centre[a] < origin[a] ? origin[a] : origin[a] + size[a];
      const Eigen::Vector3f normal = camera_from_world.linear().col(a) / (face - centre[a]);
      f.face_x[static_cast<std::size_t>(a)] = normal.dot(view.ray_x);
      f.face_y[static_cast<std::size_t>(a)] = normal.dot(view.ray_y);
      f.face_1[static_cast<std::size_t>(a)] = normal.dot(view.ray_0);
    }
    if (straddles) {  // covers whatever it may: the whole image
      f.x0 = 0;
      f.x1 = camera.width - 1;
      f.y0 = 0;
      f.y1 = camera.height - 1;
      return f;
    }
    // Pixels whose centre lies within the rectangle, widened by one for the pixel's extent.
    f.x0 = std::max(0, detail::floor_to_int(u_min));
    f.x1 = std::min(camera.width - 1, detail::floor_to_int(u_max) + 1);
    f.y0 = std::max(0, detail::floor_to_int(v_min));
    f.y1 = std::min(camera.height - 1, detail::floor_to_int(v_max) + 1);
    return f;
  }

  int width_;
  static constexpr float kInfinity = std::numeric_limits<float>::infinity();
  std::vector<float> inverse_near_, far_;  // the near end kept as 1 / depth (0: none)
};

// The march's block cache: 512 slots (8x8x8 blocks), as rays cross more than 4 blocks along an
// axis (measured on 7-Scenes frames: 9.8% of lookups missed with 64 slots, 4.4% with 512, and the
// ray-cast took 3% less time).
using MarchBlockCache = detail::BasicBlockCache<3>;

// The rays a thread marches together, one per lane, stored as arrays of lanes so that a step
// advances all of them as vectors. Each step's voxel load depends on the previous step's value:
// a lone ray would wait on memory at every step, and its steps are mostly index arithmetic.
struct MarchLanes {
  // Measured on 640x480 frames with AVX2: 16 (2 vectors, whose steps overlap) against 8, 24, 32.
  static constexpr int kCount = 16;
  // In voxel units per metre of camera z (the ray from the camera centre, in voxel units).
  alignas(32) std::array<float, kCount> direction_x, direction_y, direction_z;
  alignas(32) std::array<float, kCount> z, z_end;  // the next sample's camera z, and where to stop
  alignas(32) std::array<float, kCount> voxel_step;  // camera z per voxel along the ray
  // The last sample in front of the surface, while have_previous; at a crossing, tsdf is the
  // value at z, the first sample at or behind it.
  alignas(32) std::array<float, kCount> previous_z, previous_tsdf, tsdf;
  alignas(32) std::array<std::int32_t, kCount> have_previous;  // -1 / 0
  alignas(32) std::array<std::int32_t, kCount> marching;       // -1: the lane's ray is being marched
  Eigen::Vector3f direction(int r) const { return {direction_x[r], direction_y[r], direction_z[r]}; }
};

// The rays of the pixels, and the limits of their marches.
struct RayFan {
  // The ray of pixel (x, y) in voxel units per metre of camera z, ray_0 + x ray_x + y ray_y: no
  // division per pixel.
  Eigen::Vector3f ray_0, ray_x, ray_y;
  float min_depth = 0.0f, max_depth = 0.0f;
  float end_voxels = 0.0f;  // how far past its range a ray's march may go, in voxels
};

// The marches of one row of pixels as they start: each ray's direction (RayFan's units), camera z
// per voxel, first sample's z (a voxel before the nearest surface cell) and the z where it ends
// (a step past the farthest, where a sample behind it can still land), and -1 in `valid` where
// the pixel has a march (a non-empty range within the depth limits). Made a row at a time, as
// vectors where the CPU has AVX2.
struct RowRays {
  explicit RowRays(int width)
      : direction_x(width), direction_y(width), direction_z(width), voxel_step(width), z(width), z_end(width),
        valid(width) {}
  std::vector<float> direction_x, direction_y, direction_z, voxel_step, z, z_end;
  std::vector<std::int32_t> valid;
};

// Pixel (x, y)'s march, into row.
inline void row_ray(const RangeImage& ranges, const RayFan& fan, int x, int y, RowRays& row) {
  const auto [z_near, z_far] = ranges.range(x, y);
  const Eigen::Vector3f direction = fan.ray_0 + static_cast<float>(x) * fan.ray_x + static_cast<float>(y) * fan.ray_y;
  const float voxel_step = 1.0f / direction.norm();
  const float z = std::max(z_near - voxel_step, fan.min_depth);
  const float z_end = std::min(z_far + fan.end_voxels * voxel_step, fan.max_depth);
  const auto i = static_cast<std::size_t>(x);
  row.direction_x[i] = direction.x();
  row.direction_y[i] = direction.y();
  row.direction_z[i] = direction.z();
  row.voxel_step[i] = voxel_step;
  row.z[i] = z;
  row.z_end[i] = z_end;
  row.valid[i] = z_near <= z_far && z <= z_end ? -1 : 0;
}

void row_rays_scalar(const RangeImage& ranges, const RayFan& fan, int y, RowRays& row) {
  for (int x = 0; x < static_cast<int>(row.valid.size()); ++x) row_ray(ranges, fan, x, y, row);
}

enum class Step { kMarching, kCrossed, kMissed };

// Advances lane r's march by one sample: past an unallocated block, by a voxel through
// unobserved ones, else by a fraction of the TSDF distance; stops at the first + to - crossing.
template <typename T>
Step advance(const detail::GridView<T>& view, MarchBlockCache& cache, MarchLanes& m, int r,
             const Eigen::Vector3f& origin, float truncation_voxels, float step_fraction) {
  float& z = m.z[r];
  if (!(z <= m.z_end[r])) return Step::kMissed;
  const Eigen::Vector3f direction = m.direction(r);
  const Eigen::Vector3f q = origin + z * direction;
  const Eigen::Vector3i voxel = detail::floor_vector(q);
  const Eigen::Vector3i block = TsdfVolume::block_of(voxel);
  const std::int64_t block_index = cache.find(*view.hash, block);
  if (block_index < 0) {
    // Skip to where the ray leaves this unallocated block.
    float exit = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (direction[a] == 0.0f) continue;
      const float face = static_cast<float>((block[a] + (direction[a] > 0.0f ? 1 : 0)) * kBlockSide);
      exit = std::min(exit, (face - q[a]) / direction[a]);
    }
    z += std::max(exit, 0.0f) + 1e-3f * m.voxel_step[r];
    m.have_previous[r] = 0;
    return Step::kMarching;
  }
  const auto i = static_cast<std::size_t>(block_index) * kBlockVoxels + static_cast<std::size_t>(TsdfVolume::local_index(voxel));
  if (!detail::observed(view, i)) {
    z += m.voxel_step[r];
    m.have_previous[r] = 0;
    return Step::kMarching;
  }
  const float tsdf = detail::decode(view.tsdf[i]);
  if (tsdf <= 0.0f) {
    if (!m.have_previous[r]) return Step::kMissed;  // entered behind a surface: seen from its back
    m.tsdf[r] = tsdf;
    return Step::kCrossed;
  }
  m.previous_z[r] = z;
  m.previous_tsdf[r] = tsdf;
  m.have_previous[r] = -1;
  z += std::max(1.0f, step_fraction * tsdf * truncation_voxels) * m.voxel_step[r];
  return Step::kMarching;
}

// Advances every marching lane by one sample (advance()); bit r of `crossed` / `missed` is set
// where lane r crossed the surface / missed it, and the lane stops marching.
template <typename T>
void march_scalar(const detail::GridView<T>& view, MarchBlockCache& cache, MarchLanes& m, const Eigen::Vector3f& origin,
                  float truncation_voxels, float step_fraction, unsigned& crossed, unsigned& missed) {
  crossed = missed = 0;
  for (int r = 0; r < MarchLanes::kCount; ++r) {
    if (!m.marching[r]) continue;
    const Step step = advance(view, cache, m, r, origin, truncation_voxels, step_fraction);
    if (step == Step::kMarching) continue;
    m.marching[r] = 0;
    (step == Step::kCrossed ? crossed : missed) |= 1u << r;
  }
}

#if defined(__x86_64__)
// The AVX2 kernels: march_scalar and refine_scalar with 8 lanes to a vector, every lane computing
// what the scalar rules compute for its ray, in the same order, so that both paths give the same
// bits. Cache entries and voxels are gathered; the rare lanes that miss a cache, and the
// crossings that need bisection, are handled one at a time.
using Floats8 = Lanes<8>::Floats;
using Ints8 = Lanes<8>::Ints;

// out[k] = the 32-bit word at byte offset 4 index[k] from base where mask[k] is set, else 0
// (lanes not set read nothing).
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline Ints8 gather_words(const void* base, const Ints8& index,
                                                                      const Ints8& mask) {
  return reinterpret_cast<Ints8>(_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), static_cast<const int*>(base),
                                                             reinterpret_cast<__m256i>(index),
                                                             reinterpret_cast<__m256i>(mask), 4));
}
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline unsigned lane_bits(const Ints8& mask) {
  return static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(mask)));
}
// Whether each voxel in `mask` counts as observed (detail::observed), given its stored TSDF's test.
template <typename T>
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline Ints8 observed_lanes(const detail::GridView<T>& view,
                                                                        const Ints8& voxels, const Ints8& mask,
                                                                        const Ints8& stored_observed) {
  if (view.min_weight <= 1) return mask & stored_observed;
  // The weight byte, cut out of the aligned word holding it.
  const Ints8 words = gather_words(view.weight, voxels >> 2, mask);
  return mask & (((words >> ((voxels & 3) << 3)) & 0xFF) >= view.min_weight);
}
// The decoded TSDF of the voxels in `mask`, and whether each counts as observed. An int16 value
// is cut out of the aligned 32-bit word holding it, which lies inside the channel (a multiple of
// a block's 512 voxels long).
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline void load_voxels(const detail::GridView<std::int16_t>& view,
                                                                    const Ints8& voxels, const Ints8& mask,
                                                                    Floats8& tsdf, Ints8& observed) {
  const Ints8 words = gather_words(view.tsdf, voxels >> 1, mask);
  const Ints8 value = (words << (16 - ((voxels & 1) << 4))) >> 16;  // sign-extended
  tsdf = __builtin_convertvector(value, Floats8) * (1.0f / kTsdfScale);
  observed = observed_lanes(view, voxels, mask, value != detail::kUnobserved<std::int16_t>);
}
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline void load_voxels(const detail::GridView<float>& view,
                                                                    const Ints8& voxels, const Ints8& mask,
                                                                    Floats8& tsdf, Ints8& observed) {
  tsdf = reinterpret_cast<Floats8>(gather_words(view.tsdf, voxels, mask));
  observed = observed_lanes(view, voxels, mask, tsdf != detail::kUnobserved<float>);
}

// row_rays_scalar with 8 pixels to a vector, each lane computing what row_ray computes (Eigen's
// order for a 3-vector's norm).
INTRINSIC_TARGET_AVX2 void row_rays_avx2(const RangeImage& ranges, const RayFan& fan, int y, RowRays& row) {
  const int width = static_cast<int>(row.valid.size());
  const float* inverse_near = ranges.inverse_near_row(y);
  const float* far = ranges.far_row(y);
  const float fy = static_cast<float>(y);
  Floats8 lane;
  intrinsic::detail::lane_indices(lane);
  int x = 0;
  for (; x + 8 <= width; x += 8) {
    auto load = [x](const float* values, Floats8& v) { std::memcpy(&v, values + x, sizeof v); };
    auto store = [x](const auto& v, auto& values) { std::memcpy(values.data() + x, &v, sizeof v); };
    const Floats8 fx = lane + static_cast<float>(x);
    const Floats8 dx = fan.ray_0.x() + fx * fan.ray_x.x() + fy * fan.ray_y.x();
    const Floats8 dy = fan.ray_0.y() + fx * fan.ray_x.y() + fy * fan.ray_y.y();
    const Floats8 dz = fan.ray_0.z() + fx * fan.ray_x.z() + fy * fan.ray_y.z();
    const Floats8 norm = reinterpret_cast<Floats8>(_mm256_sqrt_ps(reinterpret_cast<__m256>(dx * dx + (dy * dy + dz * dz))));
    const Floats8 voxel_step = 1.0f / norm;
    Floats8 inverse_z_near, z_far;
    load(inverse_near, inverse_z_near);
    load(far, z_far);
    const Floats8 z_near = 1.0f / inverse_z_near;
    const Floats8 first_z = z_near - voxel_step, end_z = z_far + fan.end_voxels * voxel_step;
    const Floats8 z = first_z < fan.min_depth ? Floats8{} + fan.min_depth : first_z;  // std::max
    const Floats8 z_end = fan.max_depth < end_z ? Floats8{} + fan.max_depth : end_z;  // std::min
    store(dx, row.direction_x);
    store(dy, row.direction_y);
    store(dz, row.direction_z);
    store(voxel_step, row.voxel_step);
    store(z, row.z);
    store(z_end, row.z_end);
    store((z_near <= z_far) & (z <= z_end), row.valid);
  }
  for (; x < width; ++x) row_ray(ranges, fan, x, y, row);
}

template <typename T>
INTRINSIC_TARGET_AVX2 void march_avx2(const detail::GridView<T>& view, MarchBlockCache& cache, MarchLanes& m,
                                      const Eigen::Vector3f& origin, float truncation_voxels, float step_fraction,
                                      unsigned& crossed, unsigned& missed) {
  static_assert(MarchLanes::kCount % 8 == 0);
  crossed = missed = 0;
  for (int first = 0; first < MarchLanes::kCount; first += 8) {
    auto load = [first](const auto& lanes, auto& v) { std::memcpy(&v, lanes.data() + first, sizeof v); };
    auto store = [first](const auto& v, auto& lanes) { std::memcpy(lanes.data() + first, &v, sizeof v); };
    Floats8 z, z_end, step, dx, dy, dz, previous_z, previous_tsdf, crossed_tsdf;
    Ints8 marching, have_previous;
    load(m.marching, marching);
    load(m.z, z);
    load(m.z_end, z_end);
    load(m.voxel_step, step);
    load(m.direction_x, dx);
    load(m.direction_y, dy);
    load(m.direction_z, dz);
    load(m.have_previous, have_previous);
    load(m.previous_z, previous_z);
    load(m.previous_tsdf, previous_tsdf);
    load(m.tsdf, crossed_tsdf);
    const Ints8 live = marching & (z <= z_end);
    Ints8 stopped = marching & ~live;
    const Floats8 qx = origin.x() + z * dx, qy = origin.y() + z * dy, qz = origin.z() + z * dz;
    Ints8 vx, vy, vz;
    floor_lanes(qx, vx);
    floor_lanes(qy, vy);
    floor_lanes(qz, vz);
    const Ints8 bx = vx >> 3, by = vy >> 3, bz = vz >> 3;
    constexpr int kBits = MarchBlockCache::kBitsPerAxis, kMask = MarchBlockCache::kMask;  // MarchBlockCache::slot
    const Ints8 slot = (bx & kMask) | ((by & kMask) << kBits) | ((bz & kMask) << (2 * kBits));
    Ints8 block = gather_words(cache.index(), slot, live);
    const Ints8 cached = (gather_words(cache.x(), slot, live) == bx) & (gather_words(cache.y(), slot, live) == by) &
                         (gather_words(cache.z(), slot, live) == bz);
    // One lane at a time: two lanes may share a slot.
    for (unsigned bits = lane_bits(live & ~cached); bits; bits &= bits - 1) {
      const int k = std::countr_zero(bits);
      block[k] = cache.fill(*view.hash, slot[k], {bx[k], by[k], bz[k]});
    }
    // Unallocated: skip to where the ray leaves the block.
    const Ints8 skip = live & (block < 0);
    Floats8 exit = Floats8{} + std::numeric_limits<float>::infinity();
    auto leave = [&](const Ints8& b, const Floats8& q, const Floats8& d) {
      const Floats8 face = __builtin_convertvector((b + (d > 0.0f ? Ints8{} + 1 : Ints8{})) * kBlockSide, Floats8);
      const Floats8 t = (face - q) / d;
      exit = (d != 0.0f) & (t < exit) ? t : exit;
    };
    leave(bx, qx, dx);
    leave(by, qy, dy);
    leave(bz, qz, dz);
    const Floats8 skipped_z = z + ((exit < 0.0f ? Floats8{} : exit) + 1e-3f * step);
    // Allocated: the voxel's value.
    const Ints8 allocated = live & ~skip;
    const Ints8 voxel = (block << 9) | (vx & 7) | ((vy & 7) << 3) | ((vz & 7) << 6);
    Floats8 tsdf;
    Ints8 observed;
    load_voxels(view, voxel, allocated, tsdf, observed);
    const Ints8 unobserved = allocated & ~observed;
    const Ints8 behind = allocated & observed & (tsdf <= 0.0f);
    const Ints8 in_front = allocated & observed & ~(tsdf <= 0.0f);
    stopped |= behind & ~have_previous;  // entered behind a surface: seen from its back
    const Ints8 crossing = behind & have_previous;
    const Floats8 advanced = step_fraction * tsdf * truncation_voxels;
    const Floats8 stepped_z = z + (advanced < 1.0f ? Floats8{} + 1.0f : advanced) * step;
    previous_z = in_front ? z : previous_z;
    previous_tsdf = in_front ? tsdf : previous_tsdf;
    crossed_tsdf = crossing ? tsdf : crossed_tsdf;
    z = skip ? skipped_z : (unobserved ? z + step : (in_front ? stepped_z : z));
    have_previous = (skip | unobserved) ? Ints8{} : (in_front ? Ints8{} - 1 : have_previous);
    marching &= ~(stopped | crossing);
    store(marching, m.marching);
    store(z, m.z);
    store(have_previous, m.have_previous);
    store(previous_z, m.previous_z);
    store(previous_tsdf, m.previous_tsdf);
    store(crossed_tsdf, m.tsdf);
    crossed |= lane_bits(crossing) << first;
    missed |= lane_bits(stopped) << first;
  }
}
#else
void row_rays_avx2(const RangeImage& ranges, const RayFan& fan, int y, RowRays& row) {
  row_rays_scalar(ranges, fan, y, row);
}
template <typename T>
void march_avx2(const detail::GridView<T>& view, MarchBlockCache& cache, MarchLanes& m, const Eigen::Vector3f& origin,
                float truncation_voxels, float step_fraction, unsigned& crossed, unsigned& missed) {
  march_scalar(view, cache, m, origin, truncation_voxels, step_fraction, crossed, missed);
}
#endif

// The cells a thread gathered lately, direct-mapped by their first corner. A voxel spans several
// pixels, so neighbouring rays meet the surface in the same cells and most gathers are answered
// here, without the block lookups and the 8 loads. The entries' first corners and values are
// arrays, so that the vector refinement looks up all its lanes at once; the corners' indices,
// which only the attributes need, are kept apart and asked for by indices().
class CellCache {
 public:
  static constexpr int kSlots = 1024;
  CellCache() : index_(kSlots) {
    first_x_.fill(std::numeric_limits<std::int32_t>::min());  // none yet
    first_y_ = first_z_ = first_x_;
    observed_.fill(0);
  }
  static int slot(int x, int y, int z) {
    return static_cast<int>((static_cast<std::uint32_t>(x) * 73856093u ^ static_cast<std::uint32_t>(y) * 19349663u ^
                             static_cast<std::uint32_t>(z) * 83492791u) &
                            (kSlots - 1));
  }
  // The cell around q (detail::locate_cell) with its corners' values; false when a corner is
  // unobserved (detail::load_cell).
  template <typename T>
  bool gather(const detail::GridView<T>& view, detail::BlockCache& blocks, const Eigen::Vector3f& q, detail::Cell& cell) {
    detail::locate_cell(q, cell);
    const Eigen::Vector3i& v = cell.first;
    const int s = slot(v.x(), v.y(), v.z());
    if (first_x_[s] != v.x() || first_y_[s] != v.y() || first_z_[s] != v.z()) return fill(view, blocks, s, cell);
    for (int c = 0; c < 8; ++c) cell.tsdf[c] = tsdf_[c][s];
    return observed_[s] != 0;
  }
  // Loads cell.first's corners into slot s.
  template <typename T>
  bool fill(const detail::GridView<T>& view, detail::BlockCache& blocks, int s, detail::Cell& cell) {
    first_x_[s] = cell.first.x();
    first_y_[s] = cell.first.y();
    first_z_[s] = cell.first.z();
    const bool observed = detail::load_cell(view, blocks, cell);
    observed_[s] = observed ? -1 : 0;
    for (int c = 0; c < 8; ++c) tsdf_[c][s] = cell.tsdf[c];
    if (observed) index_[static_cast<std::size_t>(s)] = cell.index;
    return observed;
  }
  // Fills the corners' indices of a cell whose corners are all observed: from its entry if it is
  // still cached, else from the blocks.
  void indices(const BlockHash& hash, detail::BlockCache& blocks, detail::Cell& cell) const {
    const Eigen::Vector3i& v = cell.first;
    const int s = slot(v.x(), v.y(), v.z());
    if (first_x_[s] == v.x() && first_y_[s] == v.y() && first_z_[s] == v.z() && observed_[s])
      cell.index = index_[static_cast<std::size_t>(s)];
    else
      detail::cell_indices(hash, blocks, cell);
  }

  // Entries by slot: first corner, -1 where all 8 corners are observed, corner c's value.
  const std::int32_t* first_x() const { return first_x_.data(); }
  const std::int32_t* first_y() const { return first_y_.data(); }
  const std::int32_t* first_z() const { return first_z_.data(); }
  const std::int32_t* observed() const { return observed_.data(); }
  const float* tsdf(int c) const { return tsdf_[c].data(); }

 private:
  alignas(32) std::array<std::int32_t, kSlots> first_x_, first_y_, first_z_, observed_;
  alignas(32) std::array<std::array<float, kSlots>, 8> tsdf_{};
  std::vector<std::array<std::int64_t, 8>> index_;
};

// kFlat: a surface point where the field's gradient vanishes, which gives no normal and no hit.
enum class Crossing { kSurface, kNone, kUnknown, kFlat };

// A crossing under refinement: the estimate of its depth on the ray, the trilinear field there,
// the cell it lies in and, once refined, the outcome and, for kSurface, the unit normal.
struct Refinement {
  float z = 0.0f, f = 0.0f;
  detail::Cell cell;
  Crossing result = Crossing::kSurface;
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
};

// A surface point's normal: the normalised gradient of the trilinear field at it (kFlat where
// the gradient is about 0).
void set_normal(Refinement& r) {
  const Eigen::Vector3f gradient = detail::interpolant_gradient(r.cell);
  const float norm = gradient.norm();
  if (norm > 1e-6f)
    r.normal = gradient / norm;
  else
    r.result = Crossing::kFlat;
}

// The trilinear field's crossing when Newton steps do not settle within the nearest-voxel
// bracket (where the ray grazes the surface): the bracket's ends move out until the field's
// signs bracket a crossing, which is then bisected. kNone: the field stays positive two voxels
// past the nearest-voxel crossing (a ray grazing a surface's rim), and the march goes on from
// there.
template <typename T>
Crossing bisect(const detail::GridView<T>& view, detail::BlockCache& cache, CellCache& cells, MarchLanes& m, int r,
                const Eigen::Vector3f& origin, float tolerance, Refinement& out) {
  const Eigen::Vector3f direction = m.direction(r);
  const float voxel_step = m.voxel_step[r];
  auto value_at = [&](float z, float& f) {
    if (!cells.gather(view, cache, origin + z * direction, out.cell)) return false;
    f = detail::interpolate(out.cell);
    return true;
  };
  float f = 0.0f, front = m.previous_z[r], back = m.z[r];
  for (int moves = 0;; ++moves, back += voxel_step) {
    if (!value_at(back, f)) return Crossing::kUnknown;
    if (f <= 0.0f) break;
    if (moves == 2) {
      m.previous_z[r] = back;
      m.previous_tsdf[r] = f;
      m.z[r] = back + voxel_step;
      return Crossing::kNone;
    }
    front = back;
  }
  for (int moves = 0;; ++moves, front -= voxel_step) {
    if (!value_at(front, f)) return Crossing::kUnknown;
    if (f > 0.0f) break;
    if (moves == 2) return Crossing::kUnknown;
    back = front;
  }
  float zc = back;
  while (back - front > 0.01f * voxel_step) {
    zc = 0.5f * (front + back);
    if (!value_at(zc, f)) return Crossing::kUnknown;
    if (std::abs(f) < tolerance) break;
    (f > 0.0f ? front : back) = zc;
  }
  out.z = zc;
  return Crossing::kSurface;
}

// The surface points of the crossings of the lanes in `crossed` (bit r: lane r), each between
// its ray's previous_z and z: a secant estimate from the nearest-voxel values, then Newton steps
// along the ray on the trilinear field until it is within `tolerance` of zero; where Newton
// leaves the bracket or does not settle in 4 steps, bisect. kSurface fills out[r].z (camera depth),
// the unit normal (set_normal) and the surface point's cell: its first corner and the point's
// fraction in it, which the attributes need; kFlat: no normal there; kUnknown: a corner of a cell
// needed is unobserved. Each step runs over all the crossings in turn: one crossing's
// steps form a chain (a division, a cell lookup, an interpolation), and the chains of different
// rays overlap.
template <typename T>
void refine_scalar(const detail::GridView<T>& view, detail::BlockCache& cache, CellCache& cells, MarchLanes& m,
                   const Eigen::Vector3f& origin, unsigned crossed, float tolerance,
                   std::array<Refinement, MarchLanes::kCount>& out) {
  enum class Phase { kNewton, kSettled, kBisect, kUnknown };
  std::array<Phase, MarchLanes::kCount> phase{};
  auto each = [crossed](auto&& body) {
    for (unsigned bits = crossed; bits; bits &= bits - 1) body(std::countr_zero(bits));
  };
  each([&](int k) {
    Refinement& r = out[k];
    r.z = m.previous_z[k] + (m.z[k] - m.previous_z[k]) * m.previous_tsdf[k] / (m.previous_tsdf[k] - m.tsdf[k]);
    phase[k] = cells.gather(view, cache, origin + r.z * m.direction(k), r.cell) ? Phase::kNewton : Phase::kUnknown;
    if (phase[k] == Phase::kNewton) r.f = detail::interpolate(r.cell);
  });
  bool stepping = true;
  for (int iteration = 0; iteration < 4 && stepping; ++iteration) {
    stepping = false;
    each([&](int k) {
      if (phase[k] != Phase::kNewton) return;
      Refinement& r = out[k];
      if (std::abs(r.f) < tolerance) {
        phase[k] = Phase::kSettled;
        return;
      }
      const Eigen::Vector3f direction = m.direction(k);
      const float slope = detail::interpolant_gradient(r.cell).dot(direction);
      if (!(slope < 0.0f)) {
        phase[k] = Phase::kBisect;
        return;
      }
      r.z -= r.f / slope;
      if (!(r.z > m.previous_z[k] - m.voxel_step[k] && r.z < m.z[k] + m.voxel_step[k])) {
        phase[k] = Phase::kBisect;
        return;
      }
      stepping = true;
      // Still inside the same cell: only the position within it changes.
      const Eigen::Vector3f q = origin + r.z * direction;
      const Eigen::Vector3f fraction = q.array() - 0.5f - r.cell.first.cast<float>().array();
      if (fraction.minCoeff() >= 0.0f && fraction.maxCoeff() <= 1.0f) {
        r.cell.fraction = fraction;
        r.f = detail::interpolate(r.cell);
      } else if (cells.gather(view, cache, q, r.cell)) {
        r.f = detail::interpolate(r.cell);
      } else {
        phase[k] = Phase::kUnknown;
      }
    });
  }
  each([&](int k) {
    if (phase[k] == Phase::kSettled)
      out[k].result = Crossing::kSurface;
    else if (phase[k] == Phase::kUnknown)
      out[k].result = Crossing::kUnknown;
    else  // kBisect, or kNewton not settled in 4 steps
      out[k].result = bisect(view, cache, cells, m, k, origin, tolerance, out[k]);
    if (out[k].result == Crossing::kSurface) set_normal(out[k]);
  });
}

#if defined(__x86_64__)
// The cells around the points (qx, qy, qz) of the lanes in `mask`, as CellCache::gather: their
// first corners, the points' fractions in them, the corners' values, and -1 where all corners are
// observed. Lanes whose cell is not cached load it one at a time (two lanes may share a slot).
template <typename T>
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline void gather_cells(
    const detail::GridView<T>& view, detail::BlockCache& blocks, CellCache& cells, const Ints8& mask,
    const Floats8& qx, const Floats8& qy, const Floats8& qz, Ints8& first_x, Ints8& first_y, Ints8& first_z,
    Floats8& fx, Floats8& fy, Floats8& fz, std::array<Floats8, 8>& values, Ints8& observed) {
  const Floats8 sx = qx - 0.5f, sy = qy - 0.5f, sz = qz - 0.5f;
  floor_lanes(sx, first_x);
  floor_lanes(sy, first_y);
  floor_lanes(sz, first_z);
  fx = sx - __builtin_convertvector(first_x, Floats8);
  fy = sy - __builtin_convertvector(first_y, Floats8);
  fz = sz - __builtin_convertvector(first_z, Floats8);
  // CellCache::slot, lane by lane (in unsigned lanes: the products wrap).
  typedef std::uint32_t Unsigned8 __attribute__((vector_size(32)));
  const Ints8 slot = reinterpret_cast<Ints8>(
      (reinterpret_cast<Unsigned8>(first_x) * 73856093u ^ reinterpret_cast<Unsigned8>(first_y) * 19349663u ^
       reinterpret_cast<Unsigned8>(first_z) * 83492791u) &
      static_cast<std::uint32_t>(CellCache::kSlots - 1));
  const Ints8 cached = (gather_words(cells.first_x(), slot, mask) == first_x) &
                       (gather_words(cells.first_y(), slot, mask) == first_y) &
                       (gather_words(cells.first_z(), slot, mask) == first_z);
  observed = gather_words(cells.observed(), slot, mask);
  for (int c = 0; c < 8; ++c) values[c] = reinterpret_cast<Floats8>(gather_words(cells.tsdf(c), slot, mask));
  for (unsigned bits = lane_bits(mask & ~cached); bits; bits &= bits - 1) {
    const int k = std::countr_zero(bits);
    detail::Cell cell;
    cell.first = {first_x[k], first_y[k], first_z[k]};
    observed[k] = cells.fill(view, blocks, slot[k], cell) ? -1 : 0;
    for (int c = 0; c < 8; ++c) values[c][k] = cell.tsdf[c];
  }
}

// detail::interpolate and detail::interpolant_gradient, lane by lane.
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline Floats8 interpolate_lanes(const std::array<Floats8, 8>& v,
                                                                             const Floats8& fx, const Floats8& fy,
                                                                             const Floats8& fz) {
  const Floats8 x00 = v[0] + fx * (v[1] - v[0]), x10 = v[2] + fx * (v[3] - v[2]);
  const Floats8 x01 = v[4] + fx * (v[5] - v[4]), x11 = v[6] + fx * (v[7] - v[6]);
  const Floats8 y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  return y0 + fz * (y1 - y0);
}
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline Floats8 lerp_lanes(const Floats8& a, const Floats8& b,
                                                                      const Floats8& t) {
  return a + t * (b - a);
}
INTRINSIC_TARGET_AVX2 [[gnu::always_inline]] inline void gradient_lanes(const std::array<Floats8, 8>& v,
                                                                       const Floats8& fx, const Floats8& fy,
                                                                       const Floats8& fz, Floats8& gx, Floats8& gy,
                                                                       Floats8& gz) {
  gx = lerp_lanes(lerp_lanes(v[1] - v[0], v[3] - v[2], fy), lerp_lanes(v[5] - v[4], v[7] - v[6], fy), fz);
  gy = lerp_lanes(lerp_lanes(v[2] - v[0], v[3] - v[1], fx), lerp_lanes(v[6] - v[4], v[7] - v[5], fx), fz);
  gz = lerp_lanes(lerp_lanes(v[4] - v[0], v[5] - v[1], fx), lerp_lanes(v[6] - v[2], v[7] - v[3], fx), fy);
}

// refine_scalar's Newton steps with 8 lanes in AVX2 vectors, each lane computing what it would;
// the crossings whose steps leave the bracket or do not settle are bisected one at a time.
template <typename T>
INTRINSIC_TARGET_AVX2 void refine_avx2(const detail::GridView<T>& view, detail::BlockCache& blocks, CellCache& cells,
                                       MarchLanes& m, const Eigen::Vector3f& origin, unsigned crossed, float tolerance,
                                       std::array<Refinement, MarchLanes::kCount>& out) {
  for (int first = 0; first < MarchLanes::kCount; first += 8) {
    const unsigned group = (crossed >> first) & 0xFFu;
    if (!group) continue;
    auto load = [first](const auto& lanes, auto& v) { std::memcpy(&v, lanes.data() + first, sizeof v); };
    Floats8 z, previous_z, previous_tsdf, tsdf, dx, dy, dz, step;
    load(m.z, z);
    load(m.previous_z, previous_z);
    load(m.previous_tsdf, previous_tsdf);
    load(m.tsdf, tsdf);
    load(m.direction_x, dx);
    load(m.direction_y, dy);
    load(m.direction_z, dz);
    load(m.voxel_step, step);
    Ints8 mask;
    for (int k = 0; k < 8; ++k) mask[k] = (group >> k) & 1u ? -1 : 0;
    Floats8 rz = previous_z + (z - previous_z) * previous_tsdf / (previous_tsdf - tsdf);
    Ints8 first_x, first_y, first_z, observed;
    Floats8 fx, fy, fz;
    std::array<Floats8, 8> v;
    gather_cells(view, blocks, cells, mask, origin.x() + rz * dx, origin.y() + rz * dy, origin.z() + rz * dz, first_x,
                 first_y, first_z, fx, fy, fz, v, observed);
    Ints8 newton = mask & observed, unknown = mask & ~observed, settled{};
    Floats8 f = interpolate_lanes(v, fx, fy, fz);
    for (int iteration = 0; iteration < 4 && lane_bits(newton); ++iteration) {
      const Ints8 close = newton & (((f < 0.0f) ? -f : f) < tolerance);
      settled |= close;
      newton &= ~close;
      if (!lane_bits(newton)) break;  // all settled: skip the step's gradient
      Floats8 gx, gy, gz;
      gradient_lanes(v, fx, fy, fz, gx, gy, gz);
      const Floats8 slope = gx * dx + (gy * dy + gz * dz);  // Eigen's order for a 3-vector's dot
      const Floats8 next_z = rz - f / slope;
      const Ints8 stepped = newton & (slope < 0.0f) & (next_z > previous_z - step) & (next_z < z + step);
      newton = stepped;  // the others are bisected
      rz = stepped ? next_z : rz;
      const Floats8 qx = origin.x() + rz * dx, qy = origin.y() + rz * dy, qz = origin.z() + rz * dz;
      // Still inside the same cell: only the position within it changes.
      const Floats8 nx = qx - 0.5f - __builtin_convertvector(first_x, Floats8);
      const Floats8 ny = qy - 0.5f - __builtin_convertvector(first_y, Floats8);
      const Floats8 nz = qz - 0.5f - __builtin_convertvector(first_z, Floats8);
      const Ints8 inside = (nx >= 0.0f) & (ny >= 0.0f) & (nz >= 0.0f) & (nx <= 1.0f) & (ny <= 1.0f) & (nz <= 1.0f);
      const Ints8 same = stepped & inside;
      fx = same ? nx : fx;
      fy = same ? ny : fy;
      fz = same ? nz : fz;
      const Ints8 moved = stepped & ~inside;
      if (lane_bits(moved)) {
        Ints8 mx, my, mz, moved_observed;
        Floats8 mfx, mfy, mfz;
        std::array<Floats8, 8> mv;
        gather_cells(view, blocks, cells, moved, qx, qy, qz, mx, my, mz, mfx, mfy, mfz, mv, moved_observed);
        first_x = moved ? mx : first_x;
        first_y = moved ? my : first_y;
        first_z = moved ? mz : first_z;
        fx = moved ? mfx : fx;
        fy = moved ? mfy : fy;
        fz = moved ? mfz : fz;
        for (int c = 0; c < 8; ++c) v[c] = moved ? mv[c] : v[c];
        unknown |= moved & ~moved_observed;
        newton &= ~(moved & ~moved_observed);
      }
      f = newton ? interpolate_lanes(v, fx, fy, fz) : f;
    }
    // set_normal for the settled lanes, lane by lane (Eigen's order for a 3-vector's norm).
    Floats8 gx, gy, gz;
    gradient_lanes(v, fx, fy, fz, gx, gy, gz);
    const Floats8 norm = reinterpret_cast<Floats8>(_mm256_sqrt_ps(reinterpret_cast<__m256>(gx * gx + (gy * gy + gz * gz))));
    const Ints8 flat = ~(norm > 1e-6f);
    const Floats8 nx = gx / norm, ny = gy / norm, nz = gz / norm;
    for (unsigned bits = group; bits; bits &= bits - 1) {
      const int k = std::countr_zero(bits), r = first + k;
      Refinement& refined = out[r];
      refined.z = rz[k];
      refined.cell.first = {first_x[k], first_y[k], first_z[k]};
      refined.cell.fraction = {fx[k], fy[k], fz[k]};
      if (settled[k]) {
        refined.result = flat[k] ? Crossing::kFlat : Crossing::kSurface;
        refined.normal = {nx[k], ny[k], nz[k]};
      } else if (unknown[k]) {
        refined.result = Crossing::kUnknown;
      } else {  // left the bracket, or not settled in 4 steps
        refined.result = bisect(view, blocks, cells, m, r, origin, tolerance, refined);
        if (refined.result == Crossing::kSurface) set_normal(refined);
      }
    }
  }
}
#else
template <typename T>
void refine_avx2(const detail::GridView<T>& view, detail::BlockCache& blocks, CellCache& cells, MarchLanes& m,
                 const Eigen::Vector3f& origin, unsigned crossed, float tolerance,
                 std::array<Refinement, MarchLanes::kCount>& out) {
  refine_scalar(view, blocks, cells, m, origin, crossed, tolerance, out);
}
#endif

template <typename T>
std::int64_t cast_rays(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
                       const Rigid3f& world_from_camera, const RaycastOptions& options, bool attributes,
                       RaycastResult& out) {
  const RangeImage ranges(view, volume, camera, world_from_camera.inverse(), options);
  const float inv_voxel = 1.0f / volume.voxel_size();
  const Eigen::Vector3f origin = world_from_camera.translation() * inv_voxel;
  const Eigen::Matrix3f rotation = world_from_camera.linear() * inv_voxel;
  const float truncation_voxels = volume.options().truncation * inv_voxel;
  RayFan fan;
  fan.ray_0 = rotation * camera.ray(0.0f, 0.0f);
  fan.ray_x = rotation * (camera.ray(1.0f, 0.0f) - camera.ray(0.0f, 0.0f));
  fan.ray_y = rotation * (camera.ray(0.0f, 1.0f) - camera.ray(0.0f, 0.0f));
  fan.min_depth = options.min_depth;
  fan.max_depth = options.max_depth;
  fan.end_voxels = 1.0f + std::max(1.0f, options.step_fraction * truncation_voxels);
  const bool avx2 = use_avx2();
  const auto row_rays = avx2 ? &row_rays_avx2 : &row_rays_scalar;
  const auto march = avx2 ? &march_avx2<T> : &march_scalar<T>;
  const auto refine = avx2 ? &refine_avx2<T> : &refine_scalar<T>;
  const float tolerance = 0.01f / truncation_voxels;  // 1% of a voxel, in TSDF units
  constexpr int kRaysInFlight = MarchLanes::kCount;
  return parallel_reduce(
      camera.height, std::int64_t{0},
      [&](std::int64_t first, std::int64_t last) {
        MarchLanes lanes{};
        std::array<int, kRaysInFlight> pixel_x{}, pixel_y{};
        RowRays row(camera.width);  // the marches of the row being started
        MarchBlockCache march_blocks;
        detail::BlockCache blocks;  // the refinement's: neighbouring rays cross the same blocks
        CellCache cells;
        std::int64_t hits = 0;
        // The next pixel to start, row by row. Each row's outputs are cleared (no surface) as it is
        // entered, so that buffers can be reused uncleared; finish() writes the hits.
        int next_x = 0, next_y = static_cast<int>(first);
        const int y_end = static_cast<int>(last);
        auto clear_row = [&](auto& image, int y) {
          std::fill(image.row(y), image.row(y) + camera.width * image.channels(), 0);
        };
        // Starts the next pixel that has a march on lane r; false when none is left.
        auto start = [&](int r) {
          while (next_y < y_end) {
            const int x = next_x, y = next_y;
            if (x == 0) {
              clear_row(out.depth, y);
              clear_row(out.vertices, y);
              clear_row(out.normals, y);
              if (attributes) {
                clear_row(out.log_reflectance, y);
                clear_row(out.reflectance_weight, y);
                clear_row(out.stroke_id, y);
              }
              row_rays(ranges, fan, y, row);
            }
            if (++next_x == camera.width) {
              next_x = 0;
              ++next_y;
            }
            const auto i = static_cast<std::size_t>(x);
            if (!row.valid[i]) continue;
            lanes.direction_x[r] = row.direction_x[i];
            lanes.direction_y[r] = row.direction_y[i];
            lanes.direction_z[r] = row.direction_z[i];
            lanes.voxel_step[r] = row.voxel_step[i];
            lanes.z[r] = row.z[i];
            lanes.z_end[r] = row.z_end[i];
            lanes.have_previous[r] = 0;
            pixel_x[r] = x;
            pixel_y[r] = y;
            return true;
          }
          return false;
        };
        // Writes the surface point of a refined crossing.
        auto finish = [&](int r, const Refinement& refined) {
          ++hits;
          const int x = pixel_x[r], y = pixel_y[r];
          out.depth(x, y) = refined.z;
          Eigen::Map<Eigen::Vector3f>(out.vertices.pixel(x, y)) = (origin + refined.z * lanes.direction(r)) * volume.voxel_size();
          Eigen::Map<Eigen::Vector3f>(out.normals.pixel(x, y)) = refined.normal;
          if (attributes) {
            detail::Cell corners = refined.cell;
            cells.indices(*view.hash, blocks, corners);
            VoxelSample sample;
            detail::interpolate_attributes(view, corners, sample);
            Eigen::Map<Eigen::Vector3f>(out.log_reflectance.pixel(x, y)) = sample.log_reflectance;
            out.reflectance_weight(x, y) = sample.reflectance_weight;
            out.stroke_id(x, y) = sample.stroke_id;
          }
        };
        // Lanes march until they cross; crossed lanes wait until no lane marches, and are then
        // refined together. A lane that misses takes the next pixel at once.
        int marching = 0;
        auto next = [&](int r) {  // lane r's next ray, if any
          lanes.marching[r] = start(r) ? -1 : 0;
          marching += lanes.marching[r] != 0;
        };
        for (int r = 0; r < kRaysInFlight; ++r) next(r);
        std::array<Refinement, kRaysInFlight> refined;
        unsigned crossed = 0;
        while (marching > 0 || crossed) {
          if (marching > 0) {
            unsigned crossed_bits, missed_bits;
            march(view, march_blocks, lanes, origin, truncation_voxels, options.step_fraction, crossed_bits, missed_bits);
            for (; missed_bits; missed_bits &= missed_bits - 1) {
              --marching;
              next(std::countr_zero(missed_bits));
            }
            marching -= std::popcount(crossed_bits);
            crossed |= crossed_bits;
            if (marching > 0) continue;
          }
          refine(view, blocks, cells, lanes, origin, crossed, tolerance, refined);
          for (; crossed; crossed &= crossed - 1) {
            const int r = std::countr_zero(crossed);
            if (refined[r].result == Crossing::kNone) {  // marches on past the rim (bisect moved z)
              lanes.marching[r] = -1;
              ++marching;
              continue;
            }
            if (refined[r].result == Crossing::kSurface) finish(r, refined[r]);
            next(r);
          }
        }
        return hits;
      },
      [](std::int64_t a, std::int64_t b) { return a + b; }, 4);
}

}  // namespace

void RaycastOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* what) {
    if (!ok) throw InvalidArgument(std::string("RaycastOptions.") + field + " " + what);
  };
  check(std::isfinite(min_depth) && min_depth > 0.0f, "min_depth", "must be positive");
  check(std::isfinite(max_depth) && max_depth > min_depth, "max_depth", "must exceed min_depth");
  check(min_weight >= 1 && min_weight <= 255, "min_weight", "must be in 1..255");
  check(std::isfinite(step_fraction) && step_fraction > 0.0f && step_fraction <= 1.0f, "step_fraction",
        "must be in (0, 1]");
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
  out.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

RaycastResult raycast(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                      const RaycastOptions& options) {
  RaycastResult out;
  raycast(volume, camera, world_from_camera, options, out);
  return out;
}

}  // namespace intrinsic::volume
