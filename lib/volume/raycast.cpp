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
#include "intrinsic/core/parallel.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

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

// One pixel's ray, marched a step at a time. Each step's voxel load depends on the previous
// step's value, so a lone ray waits on memory at every step; a thread keeps several rays in
// flight and advances them in turn, letting their loads overlap.
struct RayMarch {
  Eigen::Vector3f origin;     // in voxel units
  Eigen::Vector3f direction;  // in voxel units per metre of camera z
  float z = 0.0f, z_end = 0.0f;
  float voxel_step = 0.0f;  // camera z per voxel along the ray
  float previous_z = 0.0f, previous_tsdf = 0.0f;
  bool have_previous = false;
  float tsdf = 0.0f;  // at z, once the march has crossed the surface
  int x = 0, y = 0;
};

enum class Step { kMarching, kCrossed, kMissed };

// Advances the march by one sample: past an unallocated block, by a voxel through unobserved
// ones, else by a fraction of the TSDF distance; stops at the first + to - crossing.
template <typename T>
Step advance(const detail::GridView<T>& view, detail::BlockCache& cache, RayMarch& m, float truncation_voxels,
             float step_fraction) {
  if (!(m.z <= m.z_end)) return Step::kMissed;
  const Eigen::Vector3f q = m.origin + m.z * m.direction;
  const Eigen::Vector3i voxel = detail::floor_vector(q);
  const Eigen::Vector3i block = TsdfVolume::block_of(voxel);
  const std::int64_t block_index = cache.find(*view.hash, block);
  if (block_index < 0) {
    // Skip to where the ray leaves this unallocated block.
    float exit = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (m.direction[a] == 0.0f) continue;
      const float face = static_cast<float>((block[a] + (m.direction[a] > 0.0f ? 1 : 0)) * kBlockSide);
      exit = std::min(exit, (face - q[a]) / m.direction[a]);
    }
    m.z += std::max(exit, 0.0f) + 1e-3f * m.voxel_step;
    m.have_previous = false;
    return Step::kMarching;
  }
  const auto i = static_cast<std::size_t>(block_index * kBlockVoxels + TsdfVolume::local_index(voxel));
  if (!detail::observed(view, i)) {
    m.z += m.voxel_step;
    m.have_previous = false;
    return Step::kMarching;
  }
  const float tsdf = detail::decode(view.tsdf[i]);
  if (tsdf <= 0.0f) {
    if (!m.have_previous) return Step::kMissed;  // entered behind a surface: seen from its back
    m.tsdf = tsdf;
    return Step::kCrossed;
  }
  m.previous_z = m.z;
  m.previous_tsdf = tsdf;
  m.have_previous = true;
  m.z += std::max(1.0f, step_fraction * tsdf * truncation_voxels) * m.voxel_step;
  return Step::kMarching;
}

// The cells a thread gathered lately, direct-mapped by their first corner. A voxel spans several
// pixels, so neighbouring rays meet the surface in the same cells and most gathers are answered
// here, without the block lookups and the 8 loads.
class CellCache {
 public:
  template <typename T>
  bool gather(const detail::GridView<T>& view, detail::BlockCache& blocks, const Eigen::Vector3f& q, detail::Cell& cell) {
    detail::locate_cell(q, cell);
    const Eigen::Vector3i& v = cell.first;
    Entry& entry = entries_[(static_cast<std::uint32_t>(v.x()) * 73856093u ^ static_cast<std::uint32_t>(v.y()) * 19349663u ^
                             static_cast<std::uint32_t>(v.z()) * 83492791u) &
                            (kSlots - 1)];
    if (entry.first == v) {
      cell.index = entry.index;
      cell.tsdf = entry.tsdf;
      return entry.observed;
    }
    entry.first = v;
    entry.observed = detail::load_cell(view, blocks, cell);
    entry.index = cell.index;
    entry.tsdf = cell.tsdf;
    return entry.observed;
  }

 private:
  static constexpr std::uint32_t kSlots = 256;
  struct Entry {
    Eigen::Vector3i first = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());  // none yet
    bool observed = false;
    std::array<std::int64_t, 8> index;
    std::array<float, 8> tsdf;
  };
  std::array<Entry, kSlots> entries_;
};

enum class Crossing { kSurface, kNone, kUnknown };

// A crossing under refinement: the estimate of its depth on the ray, the trilinear field there,
// the cell it lies in and, once refined, the outcome.
struct Refinement {
  float z = 0.0f, f = 0.0f;
  detail::Cell cell;
  Crossing result = Crossing::kSurface;
};

// The trilinear field's crossing when Newton steps do not settle within the nearest-voxel
// bracket (where the ray grazes the surface): the bracket's ends move out until the field's
// signs bracket a crossing, which is then bisected. kNone: the field stays positive two voxels
// past the nearest-voxel crossing (a ray grazing a surface's rim), and the march goes on from
// there.
template <typename T>
Crossing bisect(const detail::GridView<T>& view, detail::BlockCache& cache, CellCache& cells, RayMarch& m,
                float tolerance, Refinement& r) {
  auto value_at = [&](float z, float& f) {
    if (!cells.gather(view, cache, m.origin + z * m.direction, r.cell)) return false;
    f = detail::interpolate(r.cell);
    return true;
  };
  float f = 0.0f, front = m.previous_z, back = m.z;
  for (int moves = 0;; ++moves, back += m.voxel_step) {
    if (!value_at(back, f)) return Crossing::kUnknown;
    if (f <= 0.0f) break;
    if (moves == 2) {
      m.previous_z = back;
      m.previous_tsdf = f;
      m.z = back + m.voxel_step;
      return Crossing::kNone;
    }
    front = back;
  }
  for (int moves = 0;; ++moves, front -= m.voxel_step) {
    if (!value_at(front, f)) return Crossing::kUnknown;
    if (f > 0.0f) break;
    if (moves == 2) return Crossing::kUnknown;
    back = front;
  }
  float zc = back;
  while (back - front > 0.01f * m.voxel_step) {
    zc = 0.5f * (front + back);
    if (!value_at(zc, f)) return Crossing::kUnknown;
    if (std::abs(f) < tolerance) break;
    (f > 0.0f ? front : back) = zc;
  }
  r.z = zc;
  return Crossing::kSurface;
}

// The surface points of the crossings of rays[crossed[0..count)], each between its ray's
// previous_z and z: a secant estimate from the nearest-voxel values, then Newton steps along the
// ray on the trilinear field until it is within 1% of a voxel of zero; where Newton leaves the
// bracket or does not settle in 4 steps, bisect. kSurface fills z (camera depth) and the cell at
// the surface point; kUnknown: a corner of a cell needed is unobserved. Each step runs over all
// the crossings in turn: one crossing's steps form a chain (a division, a cell lookup, an
// interpolation), and the chains of different rays overlap.
template <typename T, std::size_t N>
void refine(const detail::GridView<T>& view, detail::BlockCache& cache, CellCache& cells, std::array<RayMarch, N>& rays,
            const std::array<int, N>& crossed, int count, float truncation_voxels, std::array<Refinement, N>& out) {
  const float tolerance = 0.01f / truncation_voxels;  // 1% of a voxel, in TSDF units
  enum class Phase { kNewton, kSettled, kBisect, kUnknown };
  std::array<Phase, N> phase{};
  for (int k = 0; k < count; ++k) {
    const RayMarch& m = rays[crossed[k]];
    Refinement& r = out[k];
    r.z = m.previous_z + (m.z - m.previous_z) * m.previous_tsdf / (m.previous_tsdf - m.tsdf);
    phase[k] = cells.gather(view, cache, m.origin + r.z * m.direction, r.cell) ? Phase::kNewton : Phase::kUnknown;
    if (phase[k] == Phase::kNewton) r.f = detail::interpolate(r.cell);
  }
  bool stepping = true;
  for (int iteration = 0; iteration < 4 && stepping; ++iteration) {
    stepping = false;
    for (int k = 0; k < count; ++k) {
      if (phase[k] != Phase::kNewton) continue;
      const RayMarch& m = rays[crossed[k]];
      Refinement& r = out[k];
      if (std::abs(r.f) < tolerance) {
        phase[k] = Phase::kSettled;
        continue;
      }
      const float slope = detail::interpolant_gradient(r.cell).dot(m.direction);
      if (!(slope < 0.0f)) {
        phase[k] = Phase::kBisect;
        continue;
      }
      r.z -= r.f / slope;
      if (!(r.z > m.previous_z - m.voxel_step && r.z < m.z + m.voxel_step)) {
        phase[k] = Phase::kBisect;
        continue;
      }
      stepping = true;
      // Still inside the same cell: only the position within it changes.
      const Eigen::Vector3f fraction = (m.origin + r.z * m.direction).array() - 0.5f - r.cell.first.cast<float>().array();
      if (fraction.minCoeff() >= 0.0f && fraction.maxCoeff() <= 1.0f) {
        r.cell.fraction = fraction;
        r.f = detail::interpolate(r.cell);
      } else if (cells.gather(view, cache, m.origin + r.z * m.direction, r.cell)) {
        r.f = detail::interpolate(r.cell);
      } else {
        phase[k] = Phase::kUnknown;
      }
    }
  }
  for (int k = 0; k < count; ++k) {
    if (phase[k] == Phase::kSettled)
      out[k].result = Crossing::kSurface;
    else if (phase[k] == Phase::kUnknown)
      out[k].result = Crossing::kUnknown;
    else  // kBisect, or kNewton not settled in 4 steps
      out[k].result = bisect(view, cache, cells, rays[crossed[k]], tolerance, out[k]);
  }
}

template <typename T>
std::int64_t cast_rays(const detail::GridView<T>& view, const TsdfVolume& volume, const PinholeCamera& camera,
                       const Rigid3f& world_from_camera, const RaycastOptions& options, bool attributes,
                       RaycastResult& out) {
  const RangeImage ranges(view, volume, camera, world_from_camera.inverse(), options);
  const float inv_voxel = 1.0f / volume.voxel_size();
  const Eigen::Vector3f origin = world_from_camera.translation() * inv_voxel;
  // The ray of pixel (x, y) in voxel units per metre of camera z, ray_0 + x ray_x + y ray_y: no
  // division per pixel.
  const Eigen::Matrix3f rotation = world_from_camera.linear() * inv_voxel;
  const Eigen::Vector3f ray_0 = rotation * camera.ray(0.0f, 0.0f);
  const Eigen::Vector3f ray_x = rotation * (camera.ray(1.0f, 0.0f) - camera.ray(0.0f, 0.0f));
  const Eigen::Vector3f ray_y = rotation * (camera.ray(0.0f, 1.0f) - camera.ray(0.0f, 0.0f));
  const float truncation_voxels = volume.options().truncation * inv_voxel;
  const float max_step_voxels = std::max(1.0f, options.step_fraction * truncation_voxels);
  // Measured on 640x480 frames: 8 rays in flight per thread (6, 12 and 16 were no faster).
  constexpr int kRaysInFlight = 8;
  return parallel_reduce(
      camera.height, std::int64_t{0},
      [&](std::int64_t first, std::int64_t last) {
        std::array<RayMarch, kRaysInFlight> rays;
        detail::BlockCache blocks;  // shared by the rays: neighbouring rays cross the same blocks
        CellCache cells;
        std::int64_t hits = 0;
        const std::int64_t pixel_end = last * camera.width;
        std::int64_t next_pixel = first * camera.width;
        // Starts the next pixel with a non-empty range on `ray`; false when none is left. Every
        // output pixel is written, hit or not, so buffers can be reused uncleared.
        auto start = [&](RayMarch& ray) {
          while (next_pixel < pixel_end) {
            const auto x = static_cast<int>(next_pixel % camera.width), y = static_cast<int>(next_pixel / camera.width);
            ++next_pixel;
            out.depth(x, y) = 0.0f;
            Eigen::Map<Eigen::Vector3f>(out.vertices.pixel(x, y)).setZero();
            Eigen::Map<Eigen::Vector3f>(out.normals.pixel(x, y)).setZero();
            if (attributes) {
              Eigen::Map<Eigen::Vector3f>(out.log_reflectance.pixel(x, y)).setZero();
              out.reflectance_weight(x, y) = 0.0f;
              out.stroke_id(x, y) = 0;
            }
            const auto [z_near, z_far] = ranges.range(x, y);
            if (!(z_near <= z_far)) continue;
            ray.origin = origin;
            ray.direction = ray_0 + static_cast<float>(x) * ray_x + static_cast<float>(y) * ray_y;
            ray.voxel_step = 1.0f / ray.direction.norm();
            // Start a voxel before the nearest surface cell; end a step past the farthest, where
            // a sample behind it can still land.
            ray.z = std::max(z_near - ray.voxel_step, options.min_depth);
            ray.z_end = std::min(z_far + (1.0f + max_step_voxels) * ray.voxel_step, options.max_depth);
            if (!(ray.z <= ray.z_end)) continue;
            ray.have_previous = false;
            ray.x = x;
            ray.y = y;
            return true;
          }
          return false;
        };
        // Writes the surface point of a refined crossing.
        auto finish = [&](const RayMarch& ray, const Refinement& r) {
          const Eigen::Vector3f gradient = detail::interpolant_gradient(r.cell);
          const float norm = gradient.norm();
          if (!(norm > 1e-6f)) return;
          ++hits;
          out.depth(ray.x, ray.y) = r.z;
          Eigen::Map<Eigen::Vector3f>(out.vertices.pixel(ray.x, ray.y)) =
              (ray.origin + r.z * ray.direction) * volume.voxel_size();
          Eigen::Map<Eigen::Vector3f>(out.normals.pixel(ray.x, ray.y)) = gradient / norm;
          if (attributes) {
            VoxelSample sample;
            detail::interpolate_attributes(view, r.cell, sample);
            Eigen::Map<Eigen::Vector3f>(out.log_reflectance.pixel(ray.x, ray.y)) = sample.log_reflectance;
            out.reflectance_weight(ray.x, ray.y) = sample.reflectance_weight;
            out.stroke_id(ray.x, ray.y) = sample.stroke_id;
          }
        };
        // Slots march until they cross; crossed slots wait until no slot marches, and are then
        // refined together.
        enum class Slot { kMarching, kCrossed, kDone };
        std::array<Slot, kRaysInFlight> slots{};
        int marching = 0;
        auto next = [&](int r) {  // the slot's next ray, if any
          slots[r] = start(rays[r]) ? Slot::kMarching : Slot::kDone;
          marching += slots[r] == Slot::kMarching;
        };
        for (int r = 0; r < kRaysInFlight; ++r) next(r);
        std::array<int, kRaysInFlight> crossed{};
        std::array<Refinement, kRaysInFlight> refined;
        int crossed_count = 0;
        while (marching > 0 || crossed_count > 0) {
          for (int r = 0; r < kRaysInFlight; ++r) {
            if (slots[r] != Slot::kMarching) continue;
            const Step result = advance(view, blocks, rays[r], truncation_voxels, options.step_fraction);
            if (result == Step::kMarching) continue;
            --marching;
            if (result == Step::kMissed) {
              next(r);
              continue;
            }
            slots[r] = Slot::kCrossed;
            crossed[crossed_count++] = r;
          }
          if (marching > 0) continue;
          refine(view, blocks, cells, rays, crossed, crossed_count, truncation_voxels, refined);
          for (int k = 0; k < crossed_count; ++k) {
            const int r = crossed[k];
            if (refined[k].result == Crossing::kNone) {  // marches on past the rim
              slots[r] = Slot::kMarching;
              ++marching;
              continue;
            }
            if (refined[k].result == Crossing::kSurface) finish(rays[r], refined[k]);
            next(r);
          }
          crossed_count = 0;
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
