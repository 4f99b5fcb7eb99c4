// TsdfVolume::integrate: allocation of the blocks in the truncation band, then the projective
// TSDF update of their voxels (Curless & Levoy's running average, capped as in KinectFusion).

#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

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
  Eigen::Vector3i previous_first = Eigen::Vector3i::Zero(), previous_last = Eigen::Vector3i::Constant(-1);
  for (int y = first_row; y < last_row; ++y) {
    const float* row = frame.depth.row(y);
    Eigen::Vector3f ray = rotation * camera.ray(0.0f, static_cast<float>(y));
    for (int x = 0; x < frame.depth.width(); ++x, ray += step_x) {
      const float d = row[x];
      if (!(d >= options.depth_min && d <= options.depth_max)) continue;
      const Eigen::Vector3f a = origin + std::max(0.0f, d - options.truncation) * ray;
      const Eigen::Vector3f b = origin + (d + options.truncation) * ray;
      const Eigen::Vector3i first = detail::floor_vector(a), last = detail::floor_vector(b);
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

// The depth at (u, v): bilinear between the four pixels around it when they all lie in
// [depth_min, depth_max] and within `blend_limit` of each other (one surface), else `nearest`,
// the nearest pixel's. Bilinear samples make the projective distance continuous across voxels,
// which the TSDF's gradient (the ray-cast normals) needs when a pixel covers more than a small
// part of a voxel.
inline float blend_depth(const ImageF& depth, float u, float v, float nearest, float depth_min, float depth_max,
                         float blend_limit) {
  const int x0 = detail::floor_to_int(u), y0 = detail::floor_to_int(v);
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.width() || y0 + 1 >= depth.height()) return nearest;
  const float* top = depth.pixel(x0, y0);
  const float* bottom = top + depth.width();
  const float d00 = top[0], d10 = top[1], d01 = bottom[0], d11 = bottom[1];
  const float low = std::min(std::min(d00, d10), std::min(d01, d11));
  const float high = std::max(std::max(d00, d10), std::max(d01, d11));
  if (!(low >= depth_min && high <= depth_max && high - low <= blend_limit)) return nearest;
  const float fx = u - static_cast<float>(x0), fy = v - static_cast<float>(y0);
  const float upper = d00 + fx * (d10 - d00), lower = d01 + fx * (d11 - d01);
  return upper + fy * (lower - upper);
}

// 1 / (w + 1) for the running averages' weights w: a multiplication instead of a division per voxel.
constexpr std::array<float, 256> kInverseCount = [] {
  std::array<float, 256> inverse{};
  for (int w = 0; w < 256; ++w) inverse[static_cast<std::size_t>(w)] = 1.0f / static_cast<float>(w + 1);
  return inverse;
}();

// Updates the voxels of one block; returns how many were updated.
template <typename T>
std::int64_t update_block(const Frame& frame, const VolumeOptions& options, const Eigen::Vector3i& block,
                          std::int64_t block_index, T* tsdf_channel, const VoxelArrays& arrays) {
  const ImageF& depth = frame.depth;
  const PinholeCamera& camera = frame.camera;
  const Eigen::Matrix3f& rotation = frame.camera_from_world_rotation;
  const float voxel = options.voxel_size;
  const Eigen::Vector3f first_centre = ((block * kBlockSide).cast<float>().array() + 0.5f) * voxel;
  const Eigen::Vector3f base = rotation * first_centre + frame.camera_from_world_translation;
  const Eigen::Vector3f step_x = rotation.col(0) * voxel, step_y = rotation.col(1) * voxel,
                        step_z = rotation.col(2) * voxel;
  const float inv_truncation = 1.0f / options.truncation;
  const float band = options.attribute_band_voxels * voxel;
  const auto max_weight = static_cast<std::uint8_t>(options.max_weight);
  const auto max_reflectance_weight = static_cast<std::uint8_t>(options.max_reflectance_weight);
  const ImageF* reflectance = arrays.log_reflectance ? frame.attributes.log_reflectance : nullptr;
  const ImageU8* strokes = arrays.stroke_id ? frame.attributes.stroke_id : nullptr;
  const int width = depth.width(), height = depth.height();
  const float blend_limit = 0.5f * options.truncation;
  std::int64_t updated = 0;
  for (int z = 0; z < kBlockSide; ++z)
    for (int y = 0; y < kBlockSide; ++y) {
      const Eigen::Vector3f row_start = base + static_cast<float>(z) * step_z + static_cast<float>(y) * step_y;
      const std::size_t row_index = static_cast<std::size_t>(block_index) * kBlockVoxels +
                                    static_cast<std::size_t>(z * 64 + y * 8);
      // The row's camera depths and projections first, without branches, so that they vectorise.
      std::array<float, kBlockSide> depths, us, vs;
      for (int x = 0; x < kBlockSide; ++x) {
        const auto k = static_cast<std::size_t>(x);
        const Eigen::Vector3f point = row_start + static_cast<float>(x) * step_x;
        const float inv_z = 1.0f / point.z();
        depths[k] = point.z();
        us[k] = camera.fx * point.x() * inv_z + camera.cx;
        vs[k] = camera.fy * point.y() * inv_z + camera.cy;
      }
      for (int x = 0; x < kBlockSide; ++x) {
        const auto k = static_cast<std::size_t>(x);
        const float point_z = depths[k];
        if (point_z <= 0.0f) continue;
        const float u = us[k], v = vs[k];
        if (!(u > -0.5f && v > -0.5f && u < static_cast<float>(width) - 0.5f && v < static_cast<float>(height) - 0.5f))
          continue;
        const int px = static_cast<int>(u + 0.5f), py = static_cast<int>(v + 0.5f);  // nearest pixel
        const float nearest = depth(px, py);
        if (!(nearest >= options.depth_min && nearest <= options.depth_max)) continue;
        float sdf = nearest - point_z;
        // A blended depth lies within blend_limit of the nearest one: only voxels that can end up
        // inside the band need it (elsewhere it changes nothing).
        if (sdf < -options.truncation - blend_limit) continue;
        if (sdf < options.truncation + blend_limit)
          sdf = blend_depth(depth, u, v, nearest, options.depth_min, options.depth_max, blend_limit) - point_z;
        if (sdf < -options.truncation) continue;  // hidden behind the observed surface
        const std::size_t i = row_index + static_cast<std::size_t>(x);
        const float observed = std::min(1.0f, sdf * inv_truncation);
        const std::uint8_t w = arrays.weight[i];
        const float fused = w == 0 ? observed
                                   : (detail::decode(tsdf_channel[i]) * static_cast<float>(w) + observed) * kInverseCount[w];
        tsdf_channel[i] = detail::encode<T>(fused);
        arrays.weight[i] = std::min<std::uint8_t>(static_cast<std::uint8_t>(w + 1), max_weight);
        ++updated;
        if (std::abs(sdf) >= band) continue;
        if (reflectance) {
          const Eigen::Map<const Eigen::Vector3f> value(reflectance->pixel(px, py));
          if (value.allFinite()) {
            Eigen::Map<Eigen::Vector3f> stored(arrays.log_reflectance + 3 * i);
            const std::uint8_t rw = arrays.reflectance_weight[i];
            stored = (stored * static_cast<float>(rw) + value) * kInverseCount[rw];
            arrays.reflectance_weight[i] =
                std::min<std::uint8_t>(static_cast<std::uint8_t>(rw + 1), max_reflectance_weight);
          }
        }
        if (strokes) {
          const std::uint8_t id = (*strokes)(px, py);
          if (id != 0) arrays.stroke_id[i] = id;
        }
      }
    }
  return updated;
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
  summary.allocate_ms = elapsed_ms(start);

  // 2. Voxel updates, one block per task (no two tasks share a voxel).
  start = Clock::now();
  const VoxelArrays channels = arrays();
  auto update = [&](auto* tsdf_channel) {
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
  summary.update_ms = elapsed_ms(start);
  return summary;
}

}  // namespace intrinsic::volume
