#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/volume/block_hash.hpp"

namespace intrinsic::volume {

// Voxels are grouped in blocks of 8x8x8; a voxel's index inside its block is x + 8y + 64z.
inline constexpr int kBlockSide = 8;
inline constexpr int kBlockVoxels = kBlockSide * kBlockSide * kBlockSide;

// How the TSDF value of a voxel is stored. kInt16 keeps tsdf/truncation in [-1, 1] as a
// signed 16-bit fixed-point number (steps of truncation/32767, 1.2 um at 4 cm); kFloat32 exists
// to measure what the compact form costs (bench/reconstruction_bench.cpp).
enum class TsdfPrecision { kInt16, kFloat32 };

struct VolumeOptions {
  // Edge of a voxel, metres.
  float voxel_size = 0.01f;
  // Truncation distance of the signed distance, metres (at least 2 voxels). Blocks are
  // allocated only where a depth sample's truncation band passes.
  float truncation = 0.04f;
  // Running-average weight cap (1..255): once reached, new observations get weight
  // 1/(max_weight+1), an exponential average.
  int max_weight = 128;
  // Capacity: integration allocates no block beyond this count and reports it (1..2^31/512).
  std::int64_t max_blocks = std::int64_t{1} << 17;
  // Capacity in bytes (0: none beyond max_blocks): at most max_bytes / bytes_per_block() blocks,
  // so that memory_bytes() stays within it. The smaller of the two bounds applies.
  std::size_t max_bytes = 0;
  // Depth samples outside [depth_min, depth_max] (metres) are ignored.
  float depth_min = 0.1f;
  float depth_max = 4.0f;
  TsdfPrecision tsdf_precision = TsdfPrecision::kInt16;
  // Stores the attribute channels: log-reflectance (3 floats) with its own weight, and a stroke
  // id. Without them a voxel takes 3 bytes.
  bool attributes = true;
  // Weight cap of the reflectance average (1..255), the paper's temporal exponential average.
  int max_reflectance_weight = 32;
  // Attributes are fused into voxels within this many voxels of the observed surface
  // (|sdf| < band * voxel_size), the shell that ray casting and the mesh read them from.
  float attribute_band_voxels = 2.0f;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
  // Storage of one voxel in bytes, for the chosen precision and channels.
  std::size_t bytes_per_voxel() const;
  // Storage a block may take: its voxels, its coordinates and stamp, and the hash slots it can
  // cost at worst (the table doubles when half full: up to 4 slots a block).
  std::size_t bytes_per_block() const;
  // The number of blocks the volume may hold: max_blocks, lowered by max_bytes if set.
  std::int64_t block_capacity() const;
};

// Per-pixel values fused with a depth map (each optional; images of the depth's size).
struct FrameAttributes {
  // Linear-domain log-reflectance, 3 channels; non-finite pixels are skipped.
  const ImageF* log_reflectance = nullptr;
  // Stroke ids; 0 leaves a voxel's id unchanged, any other value overwrites it.
  const ImageU8* stroke_id = nullptr;
  // false: the geometry stays as it is and only the attributes of allocated, observed voxels
  // near the surface are fused (the paper stops integrating geometry once the reconstruction is
  // finished, before strokes are placed, so that the surface the strokes lie on stays put).
  bool fuse_geometry = true;
};

struct IntegrationSummary {
  std::int64_t touched_blocks = 0;  // blocks in this frame's truncation band
  std::int64_t new_blocks = 0;      // of which newly allocated
  std::int64_t dropped_blocks = 0;  // needed but refused because the capacity was reached
  std::int64_t updated_voxels = 0;
  bool capacity_reached = false;
  double allocate_seconds = 0.0;
  double update_seconds = 0.0;

  std::string brief() const;
};

// The raw channels of all allocated voxels, struct-of-arrays, indexed by voxel index
// (block * kBlockVoxels + x + 8y + 64z). Exactly one of tsdf_i16 / tsdf_f32 is set; the
// attribute pointers are null when the volume stores no attributes.
template <typename Byte, typename Short, typename Float>
struct BasicVoxelArrays {
  Short* tsdf_i16 = nullptr;     // tsdf * kTsdfScale; -32768 where never observed
  Float* tsdf_f32 = nullptr;     // tsdf in [-1, 1]; -2 where never observed
  Byte* weight = nullptr;        // 0 = never observed
  Float* log_reflectance = nullptr;  // 3 per voxel
  Byte* reflectance_weight = nullptr;
  Byte* stroke_id = nullptr;
  std::int64_t count = 0;
};
using VoxelArrays = BasicVoxelArrays<std::uint8_t, std::int16_t, float>;
using ConstVoxelArrays = BasicVoxelArrays<const std::uint8_t, const std::int16_t, const float>;

inline constexpr float kTsdfScale = 32767.0f;

// A trilinear sample of the volume at a point.
struct VoxelSample {
  float tsdf = 1.0f;                     // in [-1, 1] (signed distance / truncation)
  Eigen::Vector3f gradient = Eigen::Vector3f::Zero();  // of tsdf, per metre
  Eigen::Vector3f log_reflectance = Eigen::Vector3f::Zero();
  float reflectance_weight = 0.0f;       // interpolated; 0 when no corner has reflectance
  std::uint8_t stroke_id = 0;            // of the nearest voxel
};

// A sparse, voxel-hashed truncated signed distance field (Nießner et al. 2013, the paper's
// Sect. 4): blocks of 8^3 voxels allocated around observed surfaces, found through a spatial
// hash from block coordinates. Voxel v covers [v, v+1) * voxel_size; its value is taken at its
// centre (v + 0.5) * voxel_size. Positive values lie in front of surfaces (free space).
//
// Const member functions may be called from many threads at once; integrate() and the
// mutating accessors may not run concurrently with anything else on the same volume.
class TsdfVolume {
 public:
  explicit TsdfVolume(const VolumeOptions& options = {});

  const VolumeOptions& options() const { return options_; }
  float voxel_size() const { return options_.voxel_size; }
  bool has_attributes() const { return options_.attributes; }

  // Fuses a depth map (metres, 0 = invalid) seen by `camera` at `world_from_camera`: blocks
  // around each sample's truncation band are allocated (up to the capacity), then every voxel of
  // those blocks is updated with the projective signed distance (depth minus voxel z) at the
  // point it projects to: depth interpolated bilinearly where the four pixels around it agree
  // within half the truncation, else the nearest pixel's (pixels outside [depth_min, depth_max]
  // count as invalid). Attributes come from the nearest pixel.
  IntegrationSummary integrate(const ImageF& depth, const PinholeCamera& camera,
                               const Rigid3f& world_from_camera, const FrameAttributes& attributes = {});

  // Grid geometry.
  Eigen::Vector3i voxel_containing(const Eigen::Vector3f& world) const;
  Eigen::Vector3f voxel_center(const Eigen::Vector3i& voxel) const;
  static Eigen::Vector3i block_of(const Eigen::Vector3i& voxel) {
    return {voxel.x() >> 3, voxel.y() >> 3, voxel.z() >> 3};  // floor division by 8
  }
  static int local_index(const Eigen::Vector3i& voxel) {
    return (voxel.x() & 7) | ((voxel.y() & 7) << 3) | ((voxel.z() & 7) << 6);
  }

  // Allocated storage.
  std::int64_t block_count() const { return static_cast<std::int64_t>(block_coordinates_.size()); }
  std::int64_t voxel_count() const { return block_count() * kBlockVoxels; }
  // Voxel channels plus the hash table and block coordinates.
  std::size_t memory_bytes() const;
  bool capacity_reached() const { return capacity_reached_; }
  const Eigen::Vector3i& block_coordinates(std::int64_t block) const {
    return block_coordinates_[static_cast<std::size_t>(block)];
  }
  // Block index, or -1 when the block is not allocated.
  std::int64_t find_block(const Eigen::Vector3i& block) const {
    return BlockHash::in_range(block) ? hash_.find(BlockHash::pack(block)) : -1;
  }
  // Voxel index of integer voxel coordinates, or -1 when its block is not allocated.
  std::int64_t find_voxel(const Eigen::Vector3i& voxel) const {
    const std::int64_t block = find_block(block_of(voxel));
    return block < 0 ? -1 : block * kBlockVoxels + local_index(voxel);
  }
  Eigen::Vector3i voxel_coordinates(std::int64_t voxel_index) const;
  // The 3x3x3 neighbourhood of a voxel (itself included): entry (dx+1) + 3(dy+1) + 9(dz+1)
  // holds the index of voxel + (dx, dy, dz), or -1 where not allocated.
  std::array<std::int64_t, 27> neighbourhood(const Eigen::Vector3i& voxel) const;

  // Allocates a block (zero weight, tsdf 1) unless present; returns its index, or -1 when the
  // capacity is reached or the coordinates are out of range.
  std::int64_t allocate_block(const Eigen::Vector3i& block);

  // Decoded per-voxel values by voxel index; the TSDF of a voxel never observed reads 1.
  float tsdf(std::int64_t voxel) const;
  int weight(std::int64_t voxel) const { return weight_[static_cast<std::size_t>(voxel)]; }
  // Sets a voxel's tsdf (clamped to [-1, 1]) and weight (0..max_weight).
  void set_tsdf(std::int64_t voxel, float tsdf, int weight);

  // Raw channels for kernels that walk many voxels (see BasicVoxelArrays).
  VoxelArrays arrays();
  ConstVoxelArrays arrays() const;

  // Trilinear interpolation at a world point of the 8 voxel centres around it, with the
  // gradient of the interpolant. nullopt when one of them is unallocated or has weight below
  // `min_weight`. Attributes are interpolated over the corners that have reflectance.
  std::optional<VoxelSample> sample(const Eigen::Vector3f& world, int min_weight = 1) const;

  // The block hash, for kernels.
  const BlockHash& hash() const { return hash_; }

 private:
  void resize_channels(std::size_t blocks);

  VolumeOptions options_;
  BlockHash hash_;
  std::vector<Eigen::Vector3i> block_coordinates_;
  std::vector<std::int16_t> tsdf_i16_;
  std::vector<float> tsdf_f32_;
  std::vector<std::uint8_t> weight_;
  std::vector<float> log_reflectance_;
  std::vector<std::uint8_t> reflectance_weight_;
  std::vector<std::uint8_t> stroke_id_;
  std::vector<std::uint32_t> block_stamp_;  // last integration that touched each block
  std::uint32_t integration_count_ = 0;
  // Integration scratch, kept to avoid reallocating it every frame.
  std::vector<std::vector<std::uint64_t>> chunk_keys_;
  std::vector<std::int64_t> touched_;
  bool capacity_reached_ = false;
};

}  // namespace intrinsic::volume
