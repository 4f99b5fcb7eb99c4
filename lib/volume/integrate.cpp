// TsdfVolume::integrate: allocation of the blocks in the truncation band, then the projective
// TSDF update of their voxels (Curless & Levoy's running average, capped as in KinectFusion).

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

using intrinsic::detail::floor_lanes;
using intrinsic::detail::lane_indices;
using intrinsic::detail::Lanes;
using intrinsic::detail::use_avx2;

using Clock = std::chrono::steady_clock;


// Visits every cell of the unit grid that the segment a -> b passes through (Amanatides & Woo),
// given the cells `first` and `last` that hold its ends.
template <typename Visit>
void traverse_cells(const Eigen::Vector3f& a, const Eigen::Vector3f& b, Eigen::Vector3i cell,
                    const Eigen::Vector3i& last, Visit&& visit) {
  visit(cell);
  // The segment crosses exactly this many cell faces; with one, it ends in the face neighbour
  // (the common case for truncation bands about a block long), without the walk's setup.
  const int crossings = (last - cell).cwiseAbs().sum();
  if (crossings == 0) return;
  if (crossings == 1) {
    visit(last);
    return;
  }
  // Per axis: the step, the segment parameter of the next face crossing and its increment, kept
  // in scalars (indexing arrays by the axis would keep them in memory).
  const Eigen::Vector3f d = b - a;
  struct Axis {
    int step = 0;
    float next = std::numeric_limits<float>::infinity(), delta = std::numeric_limits<float>::infinity();
  };
  auto axis = [&](int i) {
    Axis out;
    if (d[i] > 0.0f)
      out = {1, (static_cast<float>(cell[i] + 1) - a[i]) / d[i], 1.0f / d[i]};
    else if (d[i] < 0.0f)
      out = {-1, (static_cast<float>(cell[i]) - a[i]) / d[i], -1.0f / d[i]};
    return out;
  };
  Axis ax = axis(0), ay = axis(1), az = axis(2);
  int x = cell.x(), y = cell.y(), z = cell.z();
  for (int n = 0; n < crossings; ++n) {
    if (ax.next <= ay.next && ax.next <= az.next) {
      x += ax.step;
      ax.next += ax.delta;
    } else if (ay.next <= az.next) {
      y += ay.step;
      ay.next += ay.delta;
    } else {
      z += az.step;
      az.next += az.delta;
    }
    visit(Eigen::Vector3i(x, y, z));
  }
}

struct Frame {
  const ImageF& depth;
  const PinholeCamera& camera;
  Eigen::Matrix3f camera_from_world_rotation;
  Eigen::Vector3f camera_from_world_translation;
  const FrameAttributes& attributes;
};

// Where the truncation band of a pixel's depth sample starts and ends, in block units, and the
// blocks holding its ends.
struct BandEnds {
  Eigen::Vector3f a, b;
  Eigen::Vector3i first, last;
  bool valid;  // the depth lies in [depth_min, depth_max]
};

// The band ends of a row's pixels, N at a time; pixel x's ray (block units per metre of depth)
// is ray_0 + x step_x.
template <int N>
[[gnu::always_inline]] inline void row_band_ends_lanes(const float* row, int width, const Eigen::Vector3f& origin,
                                                       const Eigen::Vector3f& ray_0, const Eigen::Vector3f& step_x,
                                                       const VolumeOptions& options, BandEnds* out) {
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  Floats lane_x;
  lane_indices(lane_x);
  for (int x = 0; x < width; x += N) {
    const int count = std::min(N, width - x);
    Floats depth{};  // 0, an invalid depth, past the row's end
    std::memcpy(&depth, row + x, static_cast<std::size_t>(count) * sizeof(float));
    const Ints valid = (depth >= options.depth_min) & (depth <= options.depth_max);
    depth = valid ? depth : Floats{};
    const Floats front = depth - options.truncation;
    const Floats near = 0.0f < front ? front : Floats{};  // std::max(0, depth - truncation)
    const Floats far = depth + options.truncation;
    const Floats lane = lane_x + static_cast<float>(x);
    Floats a[3], b[3];
    Ints first[3], last[3];
    for (int i = 0; i < 3; ++i) {
      const Floats ray = ray_0[i] + lane * step_x[i];
      a[i] = origin[i] + near * ray;
      b[i] = origin[i] + far * ray;
      floor_lanes(a[i], first[i]);
      floor_lanes(b[i], last[i]);
    }
    for (int k = 0; k < count; ++k) {
      BandEnds& ends = out[x + k];
      ends.a = {a[0][k], a[1][k], a[2][k]};
      ends.b = {b[0][k], b[1][k], b[2][k]};
      ends.first = {first[0][k], first[1][k], first[2][k]};
      ends.last = {last[0][k], last[1][k], last[2][k]};
      ends.valid = valid[k] != 0;
    }
  }
}

void row_band_ends_baseline(const float* row, int width, const Eigen::Vector3f& origin, const Eigen::Vector3f& ray_0,
                            const Eigen::Vector3f& step_x, const VolumeOptions& options, BandEnds* out) {
  row_band_ends_lanes<4>(row, width, origin, ray_0, step_x, options, out);
}
INTRINSIC_TARGET_AVX2 void row_band_ends_avx2(const float* row, int width, const Eigen::Vector3f& origin,
                                                const Eigen::Vector3f& ray_0, const Eigen::Vector3f& step_x,
                                                const VolumeOptions& options, BandEnds* out) {
  row_band_ends_lanes<8>(row, width, origin, ray_0, step_x, options, out);
}

// Packed keys of the blocks that the truncation bands of rows [first, last) pass through. A
// small direct-mapped table of recent keys drops most repeats (neighbouring pixels share
// blocks); the few left are dropped when the chunks are merged.
void band_blocks(const Frame& frame, const Rigid3f& world_from_camera, const VolumeOptions& options,
                 int first_row, int last_row, std::vector<std::uint64_t>& keys) {
  const float to_blocks = 1.0f / (options.voxel_size * kBlockSide);
  std::array<std::uint64_t, 256> recent;
  recent.fill(BlockHash::kEmptyKey);
  keys.clear();
  const Eigen::Matrix3f rotation = world_from_camera.linear() * to_blocks;
  const Eigen::Vector3f origin = world_from_camera.translation() * to_blocks;
  const PinholeCamera& camera = frame.camera;
  const Eigen::Vector3f step_x = rotation.col(0) / camera.fx;  // the ray's change from pixel to pixel
  const auto row_band_ends = use_avx2() ? &row_band_ends_avx2 : &row_band_ends_baseline;
  std::vector<BandEnds> row_ends(static_cast<std::size_t>(frame.depth.width()));
  Eigen::Vector3i previous_first = Eigen::Vector3i::Zero(), previous_last = Eigen::Vector3i::Constant(-1);
  for (int y = first_row; y < last_row; ++y) {
    row_band_ends(frame.depth.row(y), frame.depth.width(), origin, rotation * camera.ray(0.0f, static_cast<float>(y)),
                  step_x, options, row_ends.data());
    for (const BandEnds& ends : row_ends) {
      if (!ends.valid) continue;
      const Eigen::Vector3f &a = ends.a, &b = ends.b;
      const Eigen::Vector3i &first = ends.first, &last = ends.last;
      // A band within the previous pixel's end blocks, or in one of them and its face
      // neighbour, passes through the same blocks: nothing new.
      const bool same_ends = first == previous_first && last == previous_last;
      previous_first = first;
      previous_last = last;
      if (same_ends && (last - first).cwiseAbs().sum() <= 1) continue;
      auto add = [&](const Eigen::Vector3i& block) {
        const std::uint64_t key = BlockHash::pack(block);
        std::uint64_t& slot = recent[(key * 0x9E3779B97F4A7C15ull) >> 56];  // Fibonacci hashing: top 8 bits
        if (slot == key) return;
        slot = key;
        keys.push_back(key);
      };
      // The grid's range is a box: a segment with both ends inside stays inside.
      if (BlockHash::in_range(first) && BlockHash::in_range(last))
        traverse_cells(a, b, first, last, add);
      else
        traverse_cells(a, b, first, last, [&](const Eigen::Vector3i& block) {
          if (BlockHash::in_range(block)) add(block);
        });
    }
  }
}

// Helpers on Lanes' vectors for the update, always inlined (see intrinsic/core/lanes.hpp).
template <typename Floats>
[[gnu::always_inline]] inline void clamp_unit(Floats& tsdf) {  // std::clamp(tsdf, -1, 1)
  tsdf = tsdf < -1.0f ? Floats{} - 1.0f : (1.0f < tsdf ? Floats{} + 1.0f : tsdf);
}
// A row's TSDF values, decoded (detail::decode), and stored back encoded (detail::encode) in
// the lanes of `write`.
template <int N>
[[gnu::always_inline]] inline void load_tsdf(const std::int16_t* row, typename Lanes<N>::Floats& out) {
  typename Lanes<N>::Shorts stored;
  std::memcpy(&stored, row, sizeof stored);
  out = __builtin_convertvector(stored, typename Lanes<N>::Floats) * (1.0f / kTsdfScale);
}
template <int N>
[[gnu::always_inline]] inline void load_tsdf(const float* row, typename Lanes<N>::Floats& out) {
  std::memcpy(&out, row, sizeof out);
}
template <int N>
[[gnu::always_inline]] inline void store_tsdf(const typename Lanes<N>::Floats& value,
                                              const typename Lanes<N>::Ints& write, std::int16_t* row) {
  using Shorts = typename Lanes<N>::Shorts;
  typename Lanes<N>::Floats tsdf = value;
  clamp_unit(tsdf);
  const typename Lanes<N>::Floats scaled = tsdf * kTsdfScale;
  const Shorts encoded = __builtin_convertvector(
      __builtin_convertvector(scaled >= 0.0f ? scaled + 0.5f : scaled - 0.5f, typename Lanes<N>::Ints), Shorts);
  Shorts stored;
  std::memcpy(&stored, row, sizeof stored);
  stored = __builtin_convertvector(write, Shorts) ? encoded : stored;
  std::memcpy(row, &stored, sizeof stored);
}
template <int N>
[[gnu::always_inline]] inline void store_tsdf(const typename Lanes<N>::Floats& value,
                                              const typename Lanes<N>::Ints& write, float* row) {
  typename Lanes<N>::Floats tsdf = value;
  clamp_unit(tsdf);
  typename Lanes<N>::Floats stored;
  std::memcpy(&stored, row, sizeof stored);
  stored = write ? tsdf : stored;
  std::memcpy(row, &stored, sizeof stored);
}

// Updates the voxels of one block N at a time; returns how many were updated.
//
// The voxels are computed as vectors, every case for every voxel, without branches: whether a
// voxel is updated depends on the depth it projects to, which changes from voxel to voxel, and
// branches on it were mispredicted often. Every lane computes what the scalar rules would, in
// the same order, so that all instruction sets give the same bits.
template <int N, typename T>
[[gnu::always_inline]] inline std::int64_t update_block_lanes(const Frame& frame, const VolumeOptions& options,
                                                              const Eigen::Vector3i& block, std::int64_t block_index,
                                                              T* tsdf_channel, const VoxelArrays& arrays) {
  static_assert(kBlockSide % N == 0);
  using Floats = typename Lanes<N>::Floats;
  using Ints = typename Lanes<N>::Ints;
  using Bytes = typename Lanes<N>::Bytes;
  const ImageF& depth = frame.depth;
  const PinholeCamera& camera = frame.camera;
  const Eigen::Matrix3f& rotation = frame.camera_from_world_rotation;
  const float voxel = options.voxel_size;
  const Eigen::Vector3f first_centre = ((block * kBlockSide).cast<float>().array() + 0.5f) * voxel;
  const Eigen::Vector3f base = rotation * first_centre + frame.camera_from_world_translation;
  const Eigen::Vector3f step_x = rotation.col(0) * voxel, step_y = rotation.col(1) * voxel,
                        step_z = rotation.col(2) * voxel;
  const float truncation = options.truncation, inv_truncation = 1.0f / truncation;
  const float depth_min = options.depth_min, depth_max = options.depth_max;
  const float band = options.attribute_band_voxels * voxel;
  const ImageF* reflectance = arrays.log_reflectance ? frame.attributes.log_reflectance : nullptr;
  const ImageU8* strokes = arrays.stroke_id ? frame.attributes.stroke_id : nullptr;
  const bool geometry = frame.attributes.fuse_geometry;
  const int width = depth.width(), height = depth.height();
  const float* pixels = depth.data();
  // Depths are blended bilinearly where the four pixels around the projection lie in
  // [depth_min, depth_max] and within blend_limit of each other (one surface), else the nearest
  // pixel's is taken. Bilinear samples make the projective distance continuous across voxels,
  // which the TSDF's gradient (the ray-cast normals) needs when a pixel covers more than a
  // small part of a voxel. Only voxels within blend_limit of the band can be changed by it.
  const float blend_limit = 0.5f * truncation;
  const bool can_blend = width >= 2 && height >= 2;
  const int below = can_blend ? width : 0, right = can_blend ? 1 : 0;
  Floats lane_x;
  lane_indices(lane_x);
  std::int64_t updated = 0;
  for (int z = 0; z < kBlockSide; ++z)
    for (int y = 0; y < kBlockSide; ++y) {
      const Eigen::Vector3f row_start = base + static_cast<float>(z) * step_z + static_cast<float>(y) * step_y;
      for (int x = 0; x < kBlockSide; x += N) {
        const std::size_t first = static_cast<std::size_t>(block_index) * kBlockVoxels +
                                  static_cast<std::size_t>(z * 64 + y * 8 + x);
        // Camera depths and projections.
        const Floats lane = lane_x + static_cast<float>(x);
        const Floats point_z = row_start.z() + lane * step_x.z();
        const Floats inv_z = 1.0f / point_z;
        const Floats us = camera.fx * (row_start.x() + lane * step_x.x()) * inv_z + camera.cx;
        const Floats vs = camera.fy * (row_start.y() + lane * step_x.y()) * inv_z + camera.cy;
        // The nearest pixel, and the first of the four around the projection; pixel 0 for
        // voxels behind the camera or outside the image (and for the four when one of them is
        // outside), so that every load stays in the image.
        const Ints in_image = (point_z > 0.0f) & (us > -0.5f) & (vs > -0.5f) &
                              (us < static_cast<float>(width) - 0.5f) & (vs < static_cast<float>(height) - 0.5f);
        const Floats u = in_image ? us : Floats{}, v = in_image ? vs : Floats{};
        const Ints nearest_pixel =
            __builtin_convertvector(v + 0.5f, Ints) * width + __builtin_convertvector(u + 0.5f, Ints);
        Ints x0, y0;
        floor_lanes(u, x0);
        floor_lanes(v, y0);
        const Ints around =
            (can_blend ? Ints{} - 1 : Ints{}) & (x0 >= 0) & (y0 >= 0) & (x0 + 1 < width) & (y0 + 1 < height);
        const Ints corner_pixel = around ? y0 * width + x0 : Ints{};
        Floats nearest, d00, d10, d01, d11;
        for (int k = 0; k < N; ++k) {
          nearest[k] = pixels[nearest_pixel[k]];
          const float* corner = pixels + corner_pixel[k];
          d00[k] = corner[0];
          d10[k] = corner[right];
          d01[k] = corner[below];
          d11[k] = corner[below + right];
        }
        // Signed distances, and the voxels they update: those that project onto a valid depth
        // and are not hidden behind the surface.
        const Floats nearest_sdf = nearest - point_z;
        const Ints valid = in_image & (nearest >= depth_min) & (nearest <= depth_max) &
                           (nearest_sdf >= -truncation - blend_limit);
        // std::min's and std::max's rules, NaNs included.
        const Floats low = d10 < d00 ? d10 : d00, low2 = d11 < d01 ? d11 : d01;
        const Floats high = d00 < d10 ? d10 : d00, high2 = d01 < d11 ? d11 : d01;
        const Floats lowest = low2 < low ? low2 : low, highest = high < high2 ? high2 : high;
        const Ints blend = around & (nearest_sdf < truncation + blend_limit) & (lowest >= depth_min) &
                           (highest <= depth_max) & (highest - lowest <= blend_limit);
        const Floats fx = u - __builtin_convertvector(x0, Floats), fy = v - __builtin_convertvector(y0, Floats);
        const Floats upper = d00 + fx * (d10 - d00), lower = d01 + fx * (d11 - d01);
        const Floats sdf = (blend ? upper + fy * (lower - upper) : nearest) - point_z;
        Ints write = valid & (sdf >= -truncation);
        // The running averages (Curless & Levoy), the weight capped at max_weight.
        Bytes stored_weight;
        std::memcpy(&stored_weight, arrays.weight + first, sizeof stored_weight);
        const Ints weight = __builtin_convertvector(stored_weight, Ints);
        const Floats count = __builtin_convertvector(weight, Floats);
        const Floats scaled_sdf = sdf * inv_truncation;
        const Floats observed = scaled_sdf < 1.0f ? scaled_sdf : Floats{} + 1.0f;
        Floats stored;
        load_tsdf<N>(tsdf_channel + first, stored);
        if (geometry) {
          store_tsdf<N>(weight == 0 ? observed : (stored * count + observed) * (1.0f / (count + 1.0f)), write,
                        tsdf_channel + first);
          const Ints next_weight = weight + 1 < options.max_weight ? weight + 1 : Ints{} + options.max_weight;
          stored_weight = __builtin_convertvector(write ? next_weight : weight, Bytes);
          std::memcpy(arrays.weight + first, &stored_weight, sizeof stored_weight);
        } else {
          write &= weight > 0;  // attributes only where the frozen geometry was observed
        }
        for (int k = 0; k < N; ++k) updated -= write[k];
        if (!reflectance && !strokes) continue;
        // Attributes of the updated voxels near the surface, from the nearest pixel.
        for (int k = 0; k < N; ++k) {
          if (!write[k] || std::abs(sdf[k]) >= band) continue;
          const std::size_t i = first + static_cast<std::size_t>(k);
          const auto pixel = static_cast<std::size_t>(nearest_pixel[k]);
          if (reflectance) {
            const Eigen::Map<const Eigen::Vector3f> value(reflectance->data() + 3 * pixel);
            if (value.allFinite()) {
              Eigen::Map<Eigen::Vector3f> mean(arrays.log_reflectance + 3 * i);
              const std::uint8_t rw = arrays.reflectance_weight[i];
              mean = (mean * static_cast<float>(rw) + value) * (1.0f / static_cast<float>(rw + 1));
              arrays.reflectance_weight[i] = static_cast<std::uint8_t>(std::min(rw + 1, options.max_reflectance_weight));
            }
          }
          if (strokes) {
            const std::uint8_t id = strokes->data()[pixel];
            if (id != 0) arrays.stroke_id[i] = id;
          }
        }
      }
    }
  return updated;
}

template <typename T>
std::int64_t update_block_baseline(const Frame& frame, const VolumeOptions& options, const Eigen::Vector3i& block,
                                   std::int64_t block_index, T* tsdf_channel, const VoxelArrays& arrays) {
  return update_block_lanes<4>(frame, options, block, block_index, tsdf_channel, arrays);
}

template <typename T>
INTRINSIC_TARGET_AVX2 std::int64_t update_block_avx2(const Frame& frame, const VolumeOptions& options,
                                                       const Eigen::Vector3i& block, std::int64_t block_index,
                                                       T* tsdf_channel, const VoxelArrays& arrays) {
  return update_block_lanes<8>(frame, options, block, block_index, tsdf_channel, arrays);
}

void check_frame(const ImageF& depth, const PinholeCamera& camera, const FrameAttributes& attributes,
                 bool volume_has_attributes) {
  camera.validate();
  require(depth.channels() == 1 && depth.same_size(camera.width, camera.height),
          "TsdfVolume::integrate: depth must be a 1-channel image of the camera's size");
  if (attributes.log_reflectance) {
    require(volume_has_attributes, "TsdfVolume::integrate: log_reflectance given but the volume stores no attributes");
    require(attributes.log_reflectance->channels() == 3 && attributes.log_reflectance->same_size(depth),
            "TsdfVolume::integrate: log_reflectance must be a 3-channel image of the depth's size");
  }
  if (attributes.stroke_id) {
    require(volume_has_attributes, "TsdfVolume::integrate: stroke_id given but the volume stores no attributes");
    require(attributes.stroke_id->channels() == 1 && attributes.stroke_id->same_size(depth),
            "TsdfVolume::integrate: stroke_id must be a 1-channel image of the depth's size");
  }
}

}  // namespace

IntegrationSummary TsdfVolume::integrate(const ImageF& depth, const PinholeCamera& camera,
                                         const Rigid3f& world_from_camera, const FrameAttributes& attributes) {
  check_frame(depth, camera, attributes, options_.attributes);
  IntegrationSummary summary;
  const Rigid3f camera_from_world = world_from_camera.inverse();
  const Frame frame{depth, camera, camera_from_world.linear(), camera_from_world.translation(), attributes};

  // 1. Blocks of the truncation band: found per chunk of rows in parallel, then allocated
  //    serially in chunk order, so that block indices do not depend on the thread count.
  auto start = Clock::now();
  constexpr int kRowsPerChunk = 8;
  const int chunks = (depth.height() + kRowsPerChunk - 1) / kRowsPerChunk;
  chunk_keys_.resize(static_cast<std::size_t>(chunks));
  parallel_for(
      chunks,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k)
          band_blocks(frame, world_from_camera, options_, static_cast<int>(k) * kRowsPerChunk,
                      std::min(depth.height(), static_cast<int>(k + 1) * kRowsPerChunk),
                      chunk_keys_[static_cast<std::size_t>(k)]);
      },
      1);
  ++integration_count_;
  std::vector<std::int64_t>& touched = touched_;
  touched.clear();
  BlockHash dropped(16);
  const std::int64_t capacity = options_.block_capacity();
  for (const auto& keys : chunk_keys_)
    for (const std::uint64_t key : keys) {
      std::int64_t block = hash_.find(key);
      if (block < 0 && !attributes.fuse_geometry) continue;  // frozen geometry: no new blocks
      if (block < 0) {
        if (block_count() >= capacity) {
          capacity_reached_ = true;
          dropped.insert(key, 0);
          continue;
        }
        block = block_count();
        hash_.insert(key, static_cast<std::int32_t>(block));
        block_coordinates_.push_back(BlockHash::unpack(key));
        block_stamp_.push_back(0);
        ++summary.new_blocks;
      }
      auto& stamp = block_stamp_[static_cast<std::size_t>(block)];
      if (stamp != integration_count_) {
        stamp = integration_count_;
        touched.push_back(block);
      }
    }
  resize_channels(block_coordinates_.size());
  summary.touched_blocks = static_cast<std::int64_t>(touched.size());
  summary.dropped_blocks = static_cast<std::int64_t>(dropped.size());
  summary.capacity_reached = summary.dropped_blocks > 0;
  summary.allocate_seconds = seconds_since(start);

  // 2. Voxel updates, one block per task (no two tasks share a voxel).
  start = Clock::now();
  const VoxelArrays channels = arrays();
  auto update = [&](auto* tsdf_channel) {
    using T = std::remove_pointer_t<decltype(tsdf_channel)>;
    const auto update_block = use_avx2() ? &update_block_avx2<T> : &update_block_baseline<T>;
    return parallel_reduce(
        static_cast<std::int64_t>(touched.size()), std::int64_t{0},
        [&](std::int64_t first, std::int64_t last) {
          std::int64_t updated = 0;
          for (std::int64_t k = first; k < last; ++k) {
            const std::int64_t block = touched[static_cast<std::size_t>(k)];
            updated += update_block(frame, options_, block_coordinates(block), block, tsdf_channel, channels);
          }
          return updated;
        },
        [](std::int64_t a, std::int64_t b) { return a + b; }, 16);
  };
  summary.updated_voxels = channels.tsdf_f32 ? update(channels.tsdf_f32) : update(channels.tsdf_i16);
  summary.update_seconds = seconds_since(start);
  return summary;
}

}  // namespace intrinsic::volume
