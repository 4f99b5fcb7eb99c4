// Ray-cast stage: the surface cells of the blocks in view (raycast_stages.hpp).
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

#include "intrinsic/core/parallel.hpp"
#include "raycast_stages.hpp"

namespace intrinsic::volume::detail {
namespace {

constexpr int kPadded = kBlockSide + 1;  // a block's voxels and the first layer of its + neighbours

// Appends block b's surface cells. The cells on the block's + faces have corners in the
// neighbouring blocks.
template <typename T>
void add_surface_cells(const GridView<T>& view, const TsdfVolume& volume, std::int64_t b, SurfaceCells& out) {
  const Eigen::Vector3i block = volume.block_coordinates(b);
  std::array<std::int64_t, 8> blocks{};  // this block and its + neighbours, by corner_offset
  for (int c = 0; c < 8; ++c)
    blocks[static_cast<std::size_t>(c)] = c == 0 ? b : volume.find_block(block + corner_offset(c));
  // The voxel at padded coordinates (x, y, z), 0..8 each.
  auto voxel_index = [&](int x, int y, int z) -> std::int64_t {
    const std::int64_t owner = blocks[static_cast<std::size_t>((x >> 3) | ((y >> 3) << 1) | ((z >> 3) << 2))];
    return owner < 0 ? -1 : owner * kBlockVoxels + TsdfVolume::local_index({x, y, z});
  };
  // Bit x of row (y, z): voxel (x, y, z) is observed with tsdf > 0 (positive) or <= 0 (negative).
  std::array<std::uint16_t, kPadded * kPadded> positive{}, negative{};
  // The classes of `count` voxels from voxel i of a block by observed's rule, with its
  // min_weight test taken out of the loop so that the compiler vectorises it; their bits are
  // gathered 8 at a time by a multiplication (bit i of the top byte collects byte i's low bit).
  auto add_rows = [&](std::int64_t owner, int i, int count, int row) {
    if (owner < 0) return;
    std::array<std::uint8_t, kBlockVoxels> classes;
    const T* tsdf = view.tsdf + owner * kBlockVoxels + i;
    if (view.min_weight <= 1) {
      for (int k = 0; k < count; ++k)
        classes[static_cast<std::size_t>(k)] = tsdf[k] > T{} ? 1 : (tsdf[k] != kUnobserved<T> ? 2 : 0);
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
      if (i < 0 || !observed(view, static_cast<std::size_t>(i))) continue;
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
          for (int c = 0; c < 8; ++c) corners.value[c] = decode(view.tsdf[base + kStep[c]]);
        } else {
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3i corner = Eigen::Vector3i(x, y, z) + corner_offset(c);
            corners.value[c] = decode(view.tsdf[voxel_index(corner.x(), corner.y(), corner.z())]);
          }
        }
      }
    }
}

}  // namespace

template <typename T>
void surface_cells(const GridView<T>& view, const TsdfVolume& volume, const ViewGeometry& geometry,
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
          block_footprints(geometry, low, footprints);
          SurfaceCells& part = parts[static_cast<std::size_t>(k)];
          part.corners.clear();
          for (std::int64_t b = begin; b < end; ++b)
            if (!footprints[static_cast<std::size_t>(b - begin)].empty()) add_surface_cells(view, volume, b, part);
          part.finish(geometry);
        }
      },
      1);
}

template void surface_cells(const GridView<std::int16_t>&, const TsdfVolume&, const ViewGeometry&,
                            std::vector<SurfaceCells>&);
template void surface_cells(const GridView<float>&, const TsdfVolume&, const ViewGeometry&, std::vector<SurfaceCells>&);

}  // namespace intrinsic::volume::detail
