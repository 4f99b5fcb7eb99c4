#pragma once

// Building blocks of the volume's hot loops (integration, ray casting, marching cubes), written
// once over the plain struct-of-arrays channels and templated on the TSDF storage type.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include <Eigen/Core>

#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::volume::detail {

inline float decode(std::int16_t v) { return static_cast<float>(v) * (1.0f / kTsdfScale); }
inline float decode(float v) { return v; }

// The stored value of a voxel never observed (weight 0), outside the encoded range [-1, 1]: hot
// loops tell unknown voxels from the TSDF channel alone, one memory access per voxel.
template <typename T>
constexpr T kUnobserved = T{};
template <>
inline constexpr std::int16_t kUnobserved<std::int16_t> = -32768;
template <>
inline constexpr float kUnobserved<float> = -2.0f;

// Rounding and floor without libm calls (without SSE4.1 std::floor and std::lround are calls).
inline int round_to_int(float x) { return static_cast<int>(x >= 0.0f ? x + 0.5f : x - 0.5f); }
inline int floor_to_int(float x) {
  const int truncated = static_cast<int>(x);
  return truncated - (static_cast<float>(truncated) > x ? 1 : 0);
}

template <typename T>
T encode(float tsdf);
template <>
inline std::int16_t encode<std::int16_t>(float tsdf) {
  return static_cast<std::int16_t>(round_to_int(std::clamp(tsdf, -1.0f, 1.0f) * kTsdfScale));
}
template <>
inline float encode<float>(float tsdf) {
  return std::clamp(tsdf, -1.0f, 1.0f);
}

// Read-only view of a volume's channels with the TSDF stored as T.
template <typename T>
struct GridView;

// Whether voxel i counts as observed: weight >= min_weight (with min_weight 1, whether its TSDF
// is not kUnobserved).
template <typename T>
bool observed(const GridView<T>& view, std::size_t i);

template <typename T>
struct GridView {
  const BlockHash* hash = nullptr;
  const T* tsdf = nullptr;
  const std::uint8_t* weight = nullptr;
  const float* log_reflectance = nullptr;  // null without attributes
  const std::uint8_t* reflectance_weight = nullptr;
  const std::uint8_t* stroke_id = nullptr;
  float voxel_size = 0.0f;
  int min_weight = 1;
};

template <typename T>
const T* tsdf_channel(const ConstVoxelArrays& arrays);
template <>
inline const std::int16_t* tsdf_channel<std::int16_t>(const ConstVoxelArrays& arrays) {
  return arrays.tsdf_i16;
}
template <>
inline const float* tsdf_channel<float>(const ConstVoxelArrays& arrays) {
  return arrays.tsdf_f32;
}

template <typename T>
GridView<T> make_view(const TsdfVolume& volume, int min_weight) {
  const ConstVoxelArrays arrays = volume.arrays();
  GridView<T> view;
  view.hash = &volume.hash();
  view.tsdf = tsdf_channel<T>(arrays);
  view.weight = arrays.weight;
  view.log_reflectance = arrays.log_reflectance;
  view.reflectance_weight = arrays.reflectance_weight;
  view.stroke_id = arrays.stroke_id;
  view.voxel_size = volume.voxel_size();
  view.min_weight = min_weight;
  return view;
}

template <typename T>
inline bool observed(const GridView<T>& view, std::size_t i) {
  return view.min_weight <= 1 ? view.tsdf[i] != kUnobserved<T> : view.weight[i] >= view.min_weight;
}

// Calls body(GridView<T>) with T the volume's TSDF storage type.
template <typename Body>
decltype(auto) with_view(const TsdfVolume& volume, int min_weight, Body&& body) {
  if (volume.options().tsdf_precision == TsdfPrecision::kFloat32)
    return body(make_view<float>(volume, min_weight));
  return body(make_view<std::int16_t>(volume, min_weight));
}

// Remembers the blocks looked up lately, direct-mapped by the low 2 bits of each block
// coordinate (a 4-blocks-wide cube without conflicts, small enough to set up for every query):
// consecutive samples along a ray, neighbouring rays and a block's voxels mostly fall into
// blocks just seen. A hit compares the coordinates only; the range test and the hash are needed
// on a miss alone.
class BlockCache {
 public:
  static constexpr int kBits = 2;
  static constexpr int kSlots = 1 << (3 * kBits);
  static constexpr int kMask = (1 << kBits) - 1;
  BlockCache() {
    x_.fill(std::numeric_limits<std::int32_t>::min());  // a coordinate no voxel's block has
    y_ = z_ = x_;
    index_.fill(-1);
  }
  static int slot(int x, int y, int z) { return (x & kMask) | ((y & kMask) << kBits) | ((z & kMask) << (2 * kBits)); }
  std::int64_t find(const BlockHash& hash, const Eigen::Vector3i& block) {
    const int s = slot(block.x(), block.y(), block.z());
    if (((block.x() ^ x_[s]) | (block.y() ^ y_[s]) | (block.z() ^ z_[s])) == 0) return index_[s];
    x_[s] = block.x();
    y_[s] = block.y();
    z_[s] = block.z();
    // A block outside the hash's range is kept as unallocated.
    index_[s] = BlockHash::in_range(block) ? hash.find(BlockHash::pack(block)) : -1;
    return index_[s];
  }

 private:
  std::array<std::int32_t, kSlots> x_, y_, z_, index_;
};

inline Eigen::Vector3i floor_vector(const Eigen::Vector3f& q) {
  return {floor_to_int(q.x()), floor_to_int(q.y()), floor_to_int(q.z())};
}

// Index of a voxel through the cache, -1 when not allocated.
inline std::int64_t find_voxel(const BlockHash& hash, BlockCache& cache, const Eigen::Vector3i& voxel) {
  const std::int64_t block = cache.find(hash, TsdfVolume::block_of(voxel));
  return block < 0 ? -1 : block * kBlockVoxels + TsdfVolume::local_index(voxel);
}

// Corner c of a cell sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1) from its first corner.
inline Eigen::Vector3i corner_offset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

// The 8 voxel centres around a point, for trilinear interpolation.
struct Cell {
  std::array<std::int64_t, 8> index{};
  std::array<float, 8> tsdf{};
  Eigen::Vector3f fraction = Eigen::Vector3f::Zero();  // of the point inside the cell
  Eigen::Vector3i first = Eigen::Vector3i::Zero();     // voxel of corner 0
};

// Sets the cell around the point q in voxel units (world / voxel_size): its first corner and
// q's fraction in it. Voxel centres lie at integer + 0.5.
inline void locate_cell(const Eigen::Vector3f& q, Cell& cell) {
  const float sx = q.x() - 0.5f, sy = q.y() - 0.5f, sz = q.z() - 0.5f;
  const int x = floor_to_int(sx), y = floor_to_int(sy), z = floor_to_int(sz);
  cell.first = {x, y, z};
  cell.fraction = {sx - static_cast<float>(x), sy - static_cast<float>(y), sz - static_cast<float>(z)};
}

// Fills the corners' indices of the cell at cell.first; false when a corner's block is not
// allocated. Written in plain integers: it runs for each cell the ray caster's cell cache misses.
inline bool cell_indices(const BlockHash& hash, BlockCache& cache, Cell& cell) {
  const int x = cell.first.x(), y = cell.first.y(), z = cell.first.z();
  const int lx = x & 7, ly = y & 7, lz = z & 7;
  const std::int64_t block = cache.find(hash, {x >> 3, y >> 3, z >> 3});
  if (block < 0) return false;
  // Bit a set: the corners one step along axis a lie in the + neighbour block.
  const int spans = (lx == 7 ? 1 : 0) | (ly == 7 ? 2 : 0) | (lz == 7 ? 4 : 0);
  if (spans == 0) {
    static constexpr std::array<int, 8> kStep = {0, 1, 8, 9, 64, 65, 72, 73};
    const std::int64_t base = block * kBlockVoxels + (lx | (ly << 3) | (lz << 6));
    for (int c = 0; c < 8; ++c) cell.index[c] = base + kStep[c];
    return true;
  }
  // Blocks by slot (the corner offset's bits, masked by spans), each looked up once.
  std::array<std::int64_t, 8> blocks{};
  blocks[0] = block;
  for (int slot = 1; slot < 8; ++slot) {
    if ((slot & spans) != slot) continue;
    blocks[slot] = cache.find(hash, {(x >> 3) + (slot & 1), (y >> 3) + ((slot >> 1) & 1), (z >> 3) + (slot >> 2)});
    if (blocks[slot] < 0) return false;
  }
  for (int c = 0; c < 8; ++c) {
    const int local = ((lx + (c & 1)) & 7) | (((ly + ((c >> 1) & 1)) & 7) << 3) | (((lz + (c >> 2)) & 7) << 6);
    cell.index[c] = blocks[c & spans] * kBlockVoxels + local;
  }
  return true;
}

// Fills the corners' indices and TSDF values of the cell at cell.first; false when a corner is
// unallocated or observed fewer than min_weight times.
template <typename T>
bool load_cell(const GridView<T>& view, BlockCache& cache, Cell& cell) {
  if (!cell_indices(*view.hash, cache, cell)) return false;
  for (int c = 0; c < 8; ++c) {
    const auto i = static_cast<std::size_t>(cell.index[c]);
    if (!observed(view, i)) return false;
    cell.tsdf[c] = decode(view.tsdf[i]);
  }
  return true;
}

// locate_cell and load_cell for the point q.
template <typename T>
bool gather_cell(const GridView<T>& view, BlockCache& cache, const Eigen::Vector3f& q, Cell& cell) {
  locate_cell(q, cell);
  return load_cell(view, cache, cell);
}

inline float interpolate(const Cell& cell) {
  const Eigen::Vector3f& f = cell.fraction;
  const auto& v = cell.tsdf;
  const float x00 = v[0] + f.x() * (v[1] - v[0]), x10 = v[2] + f.x() * (v[3] - v[2]);
  const float x01 = v[4] + f.x() * (v[5] - v[4]), x11 = v[6] + f.x() * (v[7] - v[6]);
  const float y0 = x00 + f.y() * (x10 - x00), y1 = x01 + f.y() * (x11 - x01);
  return y0 + f.z() * (y1 - y0);
}

// Gradient of the trilinear interpolant, per voxel unit.
inline Eigen::Vector3f interpolant_gradient(const Cell& cell) {
  const Eigen::Vector3f& f = cell.fraction;
  const auto& v = cell.tsdf;
  auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
  const float dx = lerp(lerp(v[1] - v[0], v[3] - v[2], f.y()), lerp(v[5] - v[4], v[7] - v[6], f.y()), f.z());
  const float dy = lerp(lerp(v[2] - v[0], v[3] - v[1], f.x()), lerp(v[6] - v[4], v[7] - v[5], f.x()), f.z());
  const float dz = lerp(lerp(v[4] - v[0], v[5] - v[1], f.x()), lerp(v[6] - v[2], v[7] - v[3], f.x()), f.y());
  return {dx, dy, dz};
}

// Trilinear weight of corner c.
inline float corner_weight(const Eigen::Vector3f& f, int c) {
  return ((c & 1) ? f.x() : 1.0f - f.x()) * ((c & 2) ? f.y() : 1.0f - f.y()) *
         ((c & 4) ? f.z() : 1.0f - f.z());
}

// A voxel carries attributes once it was fused in the attribute band or given a stroke.
template <typename T>
bool has_attributes(const GridView<T>& view, std::size_t i) {
  return view.reflectance_weight[i] > 0 || view.stroke_id[i] != 0;
}

// Attributes of the sample, over the corners that carry attributes: log-reflectance
// interpolated (renormalised over the corners that have one), its interpolated weight, and the
// stroke id of the nearest such corner.
template <typename T>
void interpolate_attributes(const GridView<T>& view, const Cell& cell, VoxelSample& sample) {
  if (!view.log_reflectance) return;
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  float total = 0.0f, weight = 0.0f, nearest_weight = -1.0f;
  for (int c = 0; c < 8; ++c) {
    const auto i = static_cast<std::size_t>(cell.index[c]);
    if (!has_attributes(view, i)) continue;
    const float w = corner_weight(cell.fraction, c);
    if (w > nearest_weight) {
      nearest_weight = w;
      sample.stroke_id = view.stroke_id[i];
    }
    if (view.reflectance_weight[i] == 0) continue;
    sum += w * Eigen::Map<const Eigen::Vector3f>(view.log_reflectance + 3 * i);
    total += w;
    weight += w * view.reflectance_weight[i];
  }
  sample.log_reflectance = total > 0.0f ? Eigen::Vector3f(sum / total) : Eigen::Vector3f::Zero();
  sample.reflectance_weight = weight;
}

}  // namespace intrinsic::volume::detail
