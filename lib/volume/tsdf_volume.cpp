#include "intrinsic/volume/tsdf_volume.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "intrinsic/core/error.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

void check(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw InvalidArgument("VolumeOptions." + field + " " + what);
}

}  // namespace

void VolumeOptions::validate() const {
  check(std::isfinite(voxel_size) && voxel_size > 0.0f, "voxel_size", "must be a positive number of metres");
  check(std::isfinite(truncation) && truncation >= 2.0f * voxel_size, "truncation",
        "must be at least 2 voxels (" + std::to_string(2.0f * voxel_size) + " m)");
  check(max_weight >= 1 && max_weight <= 255, "max_weight", "must be in 1..255");
  check(max_blocks >= 1 && max_blocks <= std::numeric_limits<std::int32_t>::max() / kBlockVoxels,
        "max_blocks", "must be in 1..2^31/512");
  check(max_bytes == 0 || max_bytes >= 4 * bytes_per_block(), "max_bytes",
        "must be 0 (no bound) or hold at least 4 blocks (" + std::to_string(4 * bytes_per_block()) + " bytes)");
  check(std::isfinite(depth_min) && depth_min > 0.0f, "depth_min", "must be positive");
  check(std::isfinite(depth_max) && depth_max > depth_min, "depth_max", "must exceed depth_min");
  check(max_reflectance_weight >= 1 && max_reflectance_weight <= 255, "max_reflectance_weight",
        "must be in 1..255");
  check(std::isfinite(attribute_band_voxels) && attribute_band_voxels > 0.0f, "attribute_band_voxels",
        "must be positive");
}

std::size_t VolumeOptions::bytes_per_voxel() const {
  std::size_t bytes = (tsdf_precision == TsdfPrecision::kInt16 ? 2 : 4) + 1;  // tsdf + weight
  if (attributes) bytes += 3 * sizeof(float) + 1 + 1;  // log-reflectance, its weight, stroke id
  return bytes;
}

std::size_t VolumeOptions::bytes_per_block() const {
  return kBlockVoxels * bytes_per_voxel() + sizeof(Eigen::Vector3i) + sizeof(std::uint32_t) + 4 * BlockHash::kSlotBytes;
}

std::int64_t VolumeOptions::block_capacity() const {
  if (max_bytes == 0) return max_blocks;
  return std::min(max_blocks, static_cast<std::int64_t>(max_bytes / bytes_per_block()));
}

std::string IntegrationSummary::brief() const {
  char text[256];
  std::snprintf(text, sizeof text, "%lld blocks (%lld new%s), %lld voxels updated, %.1f + %.1f ms%s",
                static_cast<long long>(touched_blocks), static_cast<long long>(new_blocks),
                dropped_blocks > 0 ? (", " + std::to_string(dropped_blocks) + " dropped").c_str() : "",
                static_cast<long long>(updated_voxels), 1000.0 * allocate_seconds, 1000.0 * update_seconds,
                capacity_reached ? ", capacity reached" : "");
  return text;
}

// The hash starts small for a small capacity so that memory_bytes() stays within max_bytes: its
// table then never exceeds the 4 slots a block that bytes_per_block() counts.
TsdfVolume::TsdfVolume(const VolumeOptions& options)
    : options_(options), hash_(static_cast<std::size_t>(std::clamp<std::int64_t>(options.block_capacity(), 1, 1024))) {
  options_.validate();
}

float TsdfVolume::tsdf(std::int64_t voxel) const {
  const auto i = static_cast<std::size_t>(voxel);
  if (weight_[i] == 0) return 1.0f;
  return tsdf_f32_.empty() ? detail::decode(tsdf_i16_[i]) : tsdf_f32_[i];
}

Eigen::Vector3i TsdfVolume::voxel_containing(const Eigen::Vector3f& world) const {
  return detail::floor_vector(world / options_.voxel_size);
}

Eigen::Vector3f TsdfVolume::voxel_center(const Eigen::Vector3i& voxel) const {
  return (voxel.cast<float>().array() + 0.5f) * options_.voxel_size;
}

Eigen::Vector3i TsdfVolume::voxel_coordinates(std::int64_t voxel_index) const {
  require(voxel_index >= 0 && voxel_index < voxel_count(), "TsdfVolume::voxel_coordinates: index out of range");
  const auto local = static_cast<int>(voxel_index % kBlockVoxels);
  return block_coordinates(voxel_index / kBlockVoxels) * kBlockSide +
         Eigen::Vector3i(local & 7, (local >> 3) & 7, local >> 6);
}

std::array<std::int64_t, 27> TsdfVolume::neighbourhood(const Eigen::Vector3i& voxel) const {
  std::array<std::int64_t, 27> out{};
  detail::BlockCache cache;
  for (int dz = -1, k = 0; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx, ++k)
        out[static_cast<std::size_t>(k)] = detail::find_voxel(hash_, cache, voxel + Eigen::Vector3i(dx, dy, dz));
  return out;
}

void TsdfVolume::resize_channels(std::size_t blocks) {
  const std::size_t voxels = blocks * kBlockVoxels;
  if (voxels > weight_.capacity()) {
    // Grow geometrically, but never beyond the capacity bound.
    const std::size_t limit = static_cast<std::size_t>(options_.block_capacity()) * kBlockVoxels;
    const std::size_t target = std::min(limit, std::max(voxels, 2 * weight_.capacity()));
    auto grow = [target](auto& channel, std::size_t per_voxel) {
      if (channel.capacity() < target * per_voxel) channel.reserve(target * per_voxel);
    };
    if (options_.tsdf_precision == TsdfPrecision::kInt16)
      grow(tsdf_i16_, 1);
    else
      grow(tsdf_f32_, 1);
    grow(weight_, 1);
    if (options_.attributes) {
      grow(log_reflectance_, 3);
      grow(reflectance_weight_, 1);
      grow(stroke_id_, 1);
    }
  }
  if (options_.tsdf_precision == TsdfPrecision::kInt16)
    tsdf_i16_.resize(voxels, detail::kUnobserved<std::int16_t>);
  else
    tsdf_f32_.resize(voxels, detail::kUnobserved<float>);
  weight_.resize(voxels, 0);
  if (options_.attributes) {
    log_reflectance_.resize(3 * voxels, 0.0f);
    reflectance_weight_.resize(voxels, 0);
    stroke_id_.resize(voxels, 0);
  }
  block_stamp_.resize(blocks, 0);
}

std::int64_t TsdfVolume::allocate_block(const Eigen::Vector3i& block) {
  if (!BlockHash::in_range(block)) return -1;
  const std::uint64_t key = BlockHash::pack(block);
  const std::int32_t found = hash_.find(key);
  if (found >= 0) return found;
  if (block_count() >= options_.block_capacity()) {
    capacity_reached_ = true;
    return -1;
  }
  const auto index = static_cast<std::int32_t>(block_count());
  hash_.insert(key, index);
  block_coordinates_.push_back(block);
  resize_channels(block_coordinates_.size());
  return index;
}

void TsdfVolume::set_tsdf(std::int64_t voxel, float tsdf, int weight) {
  require(voxel >= 0 && voxel < voxel_count(), "TsdfVolume::set_tsdf: voxel index out of range");
  require(weight >= 0 && weight <= options_.max_weight, "TsdfVolume::set_tsdf: weight outside 0..max_weight");
  const auto i = static_cast<std::size_t>(voxel);
  if (tsdf_f32_.empty())
    tsdf_i16_[i] = weight > 0 ? detail::encode<std::int16_t>(tsdf) : detail::kUnobserved<std::int16_t>;
  else
    tsdf_f32_[i] = weight > 0 ? detail::encode<float>(tsdf) : detail::kUnobserved<float>;
  weight_[i] = static_cast<std::uint8_t>(weight);
}

VoxelArrays TsdfVolume::arrays() {
  VoxelArrays a;
  a.tsdf_i16 = tsdf_i16_.empty() ? nullptr : tsdf_i16_.data();
  a.tsdf_f32 = tsdf_f32_.empty() ? nullptr : tsdf_f32_.data();
  a.weight = weight_.data();
  if (options_.attributes) {
    a.log_reflectance = log_reflectance_.data();
    a.reflectance_weight = reflectance_weight_.data();
    a.stroke_id = stroke_id_.data();
  }
  a.count = voxel_count();
  return a;
}

ConstVoxelArrays TsdfVolume::arrays() const {
  const VoxelArrays a = const_cast<TsdfVolume*>(this)->arrays();
  return {a.tsdf_i16, a.tsdf_f32, a.weight, a.log_reflectance, a.reflectance_weight, a.stroke_id, a.count};
}

std::size_t TsdfVolume::memory_bytes() const {
  return static_cast<std::size_t>(voxel_count()) * options_.bytes_per_voxel() + hash_.memory_bytes() +
         block_coordinates_.size() * (sizeof(Eigen::Vector3i) + sizeof(std::uint32_t));
}

std::optional<VoxelSample> TsdfVolume::sample(const Eigen::Vector3f& world, int min_weight) const {
  return detail::with_view(*this, min_weight, [&](const auto& view) -> std::optional<VoxelSample> {
    detail::BlockCache cache;
    detail::Cell cell;
    if (!detail::gather_cell(view, cache, world / options_.voxel_size, cell)) return std::nullopt;
    VoxelSample out;
    out.tsdf = detail::interpolate(cell);
    out.gradient = detail::interpolant_gradient(cell) / options_.voxel_size;
    detail::interpolate_attributes(view, cell, out);
    return out;
  });
}

}  // namespace intrinsic::volume
