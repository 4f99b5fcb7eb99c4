#include "intrinsic/strokes/flood_fill.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "chunked.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"

namespace intrinsic::strokes {
namespace {

// Frontier voxels a chunk of one round expands (small: each takes 27 hash look-ups).
constexpr std::int64_t kFrontierGrain = 256;

// Closes a round: sorts the voxels (pixels) it found into one list whatever the order of
// their discovery, cuts it to what max_size leaves room for, and counts it. Returns whether the
// fill goes on.
template <typename Index>
bool close_round(std::vector<Index>& next, const FloodFillOptions& options, FloodFillSummary& summary) {
  std::sort(next.begin(), next.end());
  if (options.max_size > 0) {
    const auto room = static_cast<std::size_t>(options.max_size - summary.filled);
    if (next.size() >= room) {
      summary.size_limit_reached = true;
      next.resize(room);
    }
  }
  summary.filled += static_cast<std::int64_t>(next.size());
  ++summary.rounds;
  return !summary.size_limit_reached;
}

}  // namespace

void FloodFillOptions::validate() const {
  if (!(std::isfinite(epsilon) && epsilon >= 0.0f))
    throw InvalidArgument("FloodFillOptions.epsilon must be a finite number >= 0, is " + std::to_string(epsilon));
  if (max_size < 0)
    throw InvalidArgument("FloodFillOptions.max_size must be >= 0 (0: no bound), is " + std::to_string(max_size));
}

std::string FloodFillSummary::brief() const {
  char text[256];
  std::snprintf(text, sizeof text, "%lld seeds + %lld filled in %d rounds, mean (%.2f, %.2f, %.2f), %.1f ms%s",
                static_cast<long long>(seeds), static_cast<long long>(filled), rounds,
                static_cast<double>(mean_reflectance.x()), static_cast<double>(mean_reflectance.y()),
                static_cast<double>(mean_reflectance.z()), 1000.0 * seconds, size_limit_reached ? ", size limit reached" : "");
  return text;
}

FloodFillSummary flood_fill(volume::TsdfVolume& volume, std::uint8_t id, const FloodFillOptions& options) {
  options.validate();
  require(volume.has_attributes(), "flood_fill: the volume stores no attributes (VolumeOptions.attributes)");
  require(id >= 1, "flood_fill: stroke id must be >= 1");
  const auto start = detail::Clock::now();
  FloodFillSummary summary;
  const volume::VoxelArrays arrays = volume.arrays();
  const std::int64_t count = arrays.count;

  // The seeds in index order, and the mean of their reflectance (summed in chunk order).
  std::vector<std::int64_t> frontier =
      detail::gather<std::int64_t>(count, 0, [&](std::int64_t begin, std::int64_t end, std::vector<std::int64_t>& out) {
        for (std::int64_t i = begin; i < end; ++i)
          if (arrays.stroke_id[i] == id) out.push_back(i);
      });
  summary.seeds = static_cast<std::int64_t>(frontier.size());
  const Eigen::Vector4d sum = parallel_reduce(
      summary.seeds, Eigen::Vector4d::Zero().eval(),
      [&](std::int64_t begin, std::int64_t end) {
        Eigen::Vector4d partial = Eigen::Vector4d::Zero();
        for (std::int64_t k = begin; k < end; ++k) {
          const auto i = static_cast<std::size_t>(frontier[static_cast<std::size_t>(k)]);
          if (arrays.reflectance_weight[i] == 0) continue;
          const Eigen::Map<const Eigen::Vector3f> log_reflectance(arrays.log_reflectance + 3 * i);
          partial.head<3>() += log_reflectance.array().exp().matrix().cast<double>();
          partial[3] += 1.0;
        }
        return partial;
      },
      [](const Eigen::Vector4d& a, const Eigen::Vector4d& b) -> Eigen::Vector4d { return a + b; });
  if (sum[3] == 0.0) {
    summary.seconds = seconds_since(start);
    return summary;
  }
  const Eigen::Vector3f mean = (sum.head<3>() / sum[3]).cast<float>();
  summary.mean_reflectance = mean;

  // A voxel may join when it is a surface voxel with reflectance, of no stroke, and close to the
  // mean. Filled voxels get the id at the end of their round, so they no longer qualify after.
  const float epsilon2 = options.epsilon * options.epsilon;
  auto joins = [&](std::int64_t voxel) {
    const auto i = static_cast<std::size_t>(voxel);
    if (arrays.stroke_id[i] != 0 || arrays.weight[i] == 0 || arrays.reflectance_weight[i] == 0) return false;
    const Eigen::Map<const Eigen::Vector3f> log_reflectance(arrays.log_reflectance + 3 * i);
    return (log_reflectance.array().exp().matrix() - mean).squaredNorm() <= epsilon2;
  };
  // Claimed voxels: within a round two frontier voxels may reach the same neighbour, and
  // whichever claims it first lists it, once.
  std::vector<std::atomic<std::uint8_t>> visited(static_cast<std::size_t>(count));
  const volume::TsdfVolume& grid = volume;
  while (!frontier.empty()) {
    std::vector<std::int64_t> next = detail::gather<std::int64_t>(
        static_cast<std::int64_t>(frontier.size()), kFrontierGrain,
        [&](std::int64_t begin, std::int64_t end, std::vector<std::int64_t>& out) {
          for (std::int64_t k = begin; k < end; ++k) {
            const std::int64_t voxel = frontier[static_cast<std::size_t>(k)];
            // voxel_coordinates() without its range check (the frontier holds valid indices).
            const auto local = static_cast<int>(voxel % volume::kBlockVoxels);
            const Eigen::Vector3i coordinates = grid.block_coordinates(voxel / volume::kBlockVoxels) * volume::kBlockSide +
                                                Eigen::Vector3i(local & 7, (local >> 3) & 7, local >> 6);
            const auto around = grid.neighbourhood(coordinates);
            for (const std::int64_t n : around)
              if (n >= 0 && joins(n) && visited[static_cast<std::size_t>(n)].exchange(1, std::memory_order_relaxed) == 0)
                out.push_back(n);
          }
        });
    if (next.empty()) break;
    // Which chunk claimed a voxel depends on timing; the set does not.
    const bool more = close_round(next, options, summary);
    parallel_for(static_cast<std::int64_t>(next.size()), [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t k = begin; k < end; ++k) arrays.stroke_id[next[static_cast<std::size_t>(k)]] = id;
    });
    if (!more) break;
    frontier = std::move(next);
  }
  summary.seconds = seconds_since(start);
  return summary;
}

FloodFillSummary flood_fill(ImageU8& ids, std::uint8_t id, const ImageF& reflectance, const FloodFillOptions& options,
                            const ImageF& mask) {
  options.validate();
  require(id >= 1, "flood_fill: stroke id must be >= 1");
  require(ids.channels() == 1, "flood_fill: ids must have 1 channel");
  require(reflectance.channels() == 3 && reflectance.same_size(ids),
          "flood_fill: reflectance must be a 3-channel image of the ids' size");
  require(mask.empty() || (mask.channels() == 1 && mask.same_size(ids)),
          "flood_fill: mask must be empty or a 1-channel image of the ids' size");
  const auto start = detail::Clock::now();
  FloodFillSummary summary;
  const int width = ids.width(), height = ids.height();
  auto in_mask = [&](std::size_t i) { return mask.empty() || mask.data()[i] > 0.5f; };
  auto value = [&](std::size_t i) { return Eigen::Map<const Eigen::Vector3f>(reflectance.data() + 3 * i); };

  std::vector<std::size_t> frontier;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::int64_t counted = 0;
  for (std::size_t i = 0; i < ids.pixel_count(); ++i) {
    if (ids.data()[i] != id) continue;
    frontier.push_back(i);
    // Masked-out pixels hold no decomposition (their albedo is the input): they seed, unweighed.
    if (in_mask(i) && value(i).allFinite()) {
      sum += value(i).cast<double>();
      ++counted;
    }
  }
  summary.seeds = static_cast<std::int64_t>(frontier.size());
  if (counted == 0) {
    summary.seconds = seconds_since(start);
    return summary;
  }
  const Eigen::Vector3f mean = (sum / static_cast<double>(counted)).cast<float>();
  summary.mean_reflectance = mean;

  const float epsilon2 = options.epsilon * options.epsilon;
  ImageU8 visited(width, height, 1, 0);
  while (!frontier.empty()) {
    std::vector<std::size_t> next;
    for (const std::size_t p : frontier) {
      const int x = static_cast<int>(p % static_cast<std::size_t>(width)), y = static_cast<int>(p / static_cast<std::size_t>(width));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if (!ids.contains(u, v)) continue;
          const std::size_t i = ids.index(u, v);
          if (ids.data()[i] != 0 || visited.data()[i] != 0 || !in_mask(i)) continue;
          const auto r = value(i);
          if (!r.allFinite() || (r - mean).squaredNorm() > epsilon2) continue;
          visited.data()[i] = 1;
          next.push_back(i);
        }
    }
    if (next.empty()) break;
    const bool more = close_round(next, options, summary);
    for (const std::size_t i : next) ids.data()[i] = id;
    if (!more) break;
    frontier = std::move(next);
  }
  summary.seconds = seconds_since(start);
  return summary;
}

}  // namespace intrinsic::strokes
