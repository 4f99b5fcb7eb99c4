#include "intrinsic/collection/pair_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <unordered_map>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "random.hpp"

namespace intrinsic::collection {

void PairSamplingOptions::validate() const {
  require(target_cells >= 1, "PairSamplingOptions.target_cells must be >= 1");
  require(sigma_3d_fraction > 0.0, "PairSamplingOptions.sigma_3d_fraction must be > 0");
  require(sigma_normal > 0.0, "PairSamplingOptions.sigma_normal must be > 0");
  require(candidates_per_point >= 1, "PairSamplingOptions.candidates_per_point must be >= 1");
  require(max_pairs >= 1, "PairSamplingOptions.max_pairs must be >= 1");
}

KernelDensity::KernelDensity(std::span<const double> samples, int bins) {
  require(!samples.empty() && bins >= 1, "KernelDensity: needs samples and bins >= 1");
  const auto [lo, hi] = std::minmax_element(samples.begin(), samples.end());
  const double n = static_cast<double>(samples.size());
  const double mean = std::accumulate(samples.begin(), samples.end(), 0.0) / n;
  double variance = 0.0;
  for (const double s : samples) variance += (s - mean) * (s - mean);
  const double sigma = std::sqrt(variance / std::max(1.0, n - 1.0));
  bandwidth_ = sigma * std::pow(4.0 / (3.0 * n), 0.2);
  if (!(bandwidth_ > 0.0)) bandwidth_ = std::max(1e-3 * std::abs(*lo), 1e-9);
  low_ = *lo;
  step_ = std::max((*hi - *lo) / bins, 1e-12);
  // Sampling makes millions of small estimates: the work arrays are kept per thread.
  thread_local std::vector<double> counts, kernel;
  counts.assign(static_cast<std::size_t>(bins), 0.0);
  for (const double s : samples)
    counts[std::min<std::size_t>(static_cast<std::size_t>((s - low_) / step_), counts.size() - 1)] += 1.0;
  density_.assign(counts.size(), 0.0);
  const double norm = 1.0 / (n * bandwidth_ * std::sqrt(2.0 * std::numbers::pi));
  // The kernel depends on the bin distance only; it is cut where it falls below e^-12.5.
  const std::size_t reach = std::min(counts.size(), static_cast<std::size_t>(5.0 * bandwidth_ / step_) + 1);
  kernel.resize(reach);
  for (std::size_t k = 0; k < reach; ++k) {
    const double u = static_cast<double>(k) * step_ / bandwidth_;
    kernel[k] = std::exp(-0.5 * u * u);
  }
  for (std::size_t j = 0; j < counts.size(); ++j) {
    if (counts[j] == 0.0) continue;
    const std::size_t lo_bin = j >= reach ? j - reach + 1 : 0, hi_bin = std::min(counts.size(), j + reach);
    for (std::size_t i = lo_bin; i < hi_bin; ++i) density_[i] += counts[j] * kernel[i > j ? i - j : j - i];
  }
  for (double& d : density_) d *= norm;
}

double KernelDensity::operator()(double d) const {
  const double t = (d - low_) / step_ - 0.5;
  if (t <= 0.0) return density_.front();
  const std::size_t i = static_cast<std::size_t>(t);
  if (i + 1 >= density_.size()) return density_.back();
  const double f = t - static_cast<double>(i);
  return (1.0 - f) * density_[i] + f * density_[i + 1];
}

namespace {

struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};
struct CellKeyHash {
  std::size_t operator()(const CellKey& k) const {
    return static_cast<std::size_t>(k.x * 73856093ll ^ k.y * 19349663ll ^ k.z * 83492791ll);
  }
};

struct Grid {
  double size = 1.0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> centres;
  std::vector<std::vector<int>> members;  // positions in `selected`
  std::vector<int> cell_of;               // per position in `selected`
};

CellKey key_of(const Eigen::Vector3f& p, const Eigen::Vector3d& origin, double size) {
  const Eigen::Vector3d c = ((p.cast<double>() - origin) / size).array().floor();
  return {static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()), static_cast<std::int64_t>(c.z())};
}

std::size_t count_cells(std::span<const Eigen::Vector3f> positions, std::span<const int> selected,
                        const Eigen::Vector3d& origin, double size) {
  std::unordered_map<CellKey, int, CellKeyHash> cells;
  for (const int i : selected) cells.emplace(key_of(positions[i], origin, size), 0);
  return cells.size();
}

Grid build_grid(std::span<const Eigen::Vector3f> positions, std::span<const int> selected, const Eigen::Vector3d& origin,
                double size) {
  Grid grid;
  grid.size = size;
  grid.origin = origin;
  std::unordered_map<CellKey, int, CellKeyHash> index;
  grid.cell_of.resize(selected.size());
  for (std::size_t s = 0; s < selected.size(); ++s) {
    const CellKey key = key_of(positions[selected[s]], origin, size);
    auto [it, inserted] = index.emplace(key, static_cast<int>(grid.centres.size()));
    if (inserted) {
      grid.centres.push_back(origin + size * (Eigen::Vector3d(key.x, key.y, key.z).array() + 0.5).matrix());
      grid.members.emplace_back();
    }
    grid.cell_of[s] = it->second;
    grid.members[it->second].push_back(static_cast<int>(s));
  }
  return grid;
}

// Per-axis 1st and 99th percentiles of the selected points.
std::pair<Eigen::Vector3d, Eigen::Vector3d> percentile_box(std::span<const Eigen::Vector3f> positions,
                                                           std::span<const int> selected) {
  Eigen::Vector3d lo, hi;
  std::vector<double> values(selected.size());
  for (int a = 0; a < 3; ++a) {
    for (std::size_t s = 0; s < selected.size(); ++s) values[s] = positions[selected[s]][a];
    std::sort(values.begin(), values.end());
    lo[a] = values[static_cast<std::size_t>(0.01 * (values.size() - 1))];
    hi[a] = values[static_cast<std::size_t>(0.99 * (values.size() - 1))];
  }
  return {lo, hi};
}

// Inversion sampling: the index whose cumulative interval contains u·total.
std::size_t draw(const std::vector<double>& cumulative, double u) {
  const double target = u * cumulative.back();
  const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), target);
  return std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()), cumulative.size() - 1);
}

// Algorithm 1, steps 1-2: weights exp(-d²/2σ²) / f(d) made cumulative.
void cumulative_weights(std::span<const double> distances, double sigma, int bins, std::vector<double>& cumulative) {
  const KernelDensity density(distances, bins);
  cumulative.resize(distances.size());
  double total = 0.0;
  for (std::size_t k = 0; k < distances.size(); ++k) {
    const double d = distances[k];
    total += std::exp(-d * d / (2.0 * sigma * sigma)) / std::max(density(d), 1e-300);
    cumulative[k] = total;
  }
}

constexpr int kCellBins = 256;
constexpr int kNormalBins = 16;

}  // namespace

PairSamplingResult sample_candidate_pairs(std::span<const Eigen::Vector3f> positions,
                                          std::span<const Eigen::Vector3f> normals, std::span<const int> selected,
                                          const PairSamplingOptions& options) {
  options.validate();
  require(positions.size() == normals.size(), "sample_candidate_pairs: positions and normals differ in size");
  for (const int i : selected)
    require(i >= 0 && static_cast<std::size_t>(i) < positions.size(), "sample_candidate_pairs: selected index out of range");
  PairSamplingResult result;
  if (selected.size() < 2) return result;

  const auto [lo, hi] = percentile_box(positions, selected);
  result.scene_extent = (hi - lo).norm();
  Eigen::Vector3d origin = lo, top = hi;
  for (const int i : selected) {
    origin = origin.cwiseMin(positions[i].cast<double>());
    top = top.cwiseMax(positions[i].cast<double>());
  }
  const double span = std::max((top - origin).maxCoeff(), 1e-9);
  // The non-empty count falls as cells grow: bisect on log(size).
  double small = span / 4096.0, large = span * 1.01;
  for (int iteration = 0; iteration < 40; ++iteration) {
    const double mid = std::sqrt(small * large);
    if (count_cells(positions, selected, origin, mid) > static_cast<std::size_t>(options.target_cells)) small = mid;
    else large = mid;
    if (large / small < 1.01) break;
  }
  const Grid grid = build_grid(positions, selected, origin, large);
  result.grid_cells = static_cast<int>(grid.centres.size());
  result.cell_size = grid.size;
  const double sigma_3d = std::max(options.sigma_3d_fraction * result.scene_extent, 1e-12);
  const std::size_t cells = grid.centres.size();

  // Cell-level distributions: d_3D between cell centres, one per reference cell.
  std::vector<std::vector<double>> cell_cumulative(cells);
  parallel_for(static_cast<std::int64_t>(cells), [&](std::int64_t first, std::int64_t last) {
    std::vector<double> distances(cells);
    for (std::int64_t r = first; r < last; ++r) {
      for (std::size_t k = 0; k < cells; ++k) distances[k] = (grid.centres[k] - grid.centres[r]).norm();
      cumulative_weights(distances, sigma_3d, kCellBins, cell_cumulative[r]);
    }
  });

  const std::size_t per_point_cap = (options.max_pairs + selected.size() - 1) / selected.size();
  const int draws = static_cast<int>(std::min<std::size_t>(options.candidates_per_point, per_point_cap));
  std::vector<std::vector<PointPair>> per_point(selected.size());
  parallel_for(static_cast<std::int64_t>(selected.size()), [&](std::int64_t first, std::int64_t last) {
    std::vector<double> distances, cumulative;
    std::vector<int> drawn(static_cast<std::size_t>(draws)), candidates;
    for (std::int64_t s = first; s < last; ++s) {
      const int p = selected[s];
      SplitMix64 rng(detail::stream_seed(options.seed, static_cast<std::uint64_t>(s)));
      for (int& cell : drawn) cell = static_cast<int>(draw(cell_cumulative[grid.cell_of[s]], rng.uniform()));
      std::sort(drawn.begin(), drawn.end());
      per_point[s].reserve(drawn.size());
      for (std::size_t a = 0; a < drawn.size();) {
        std::size_t b = a;
        while (b < drawn.size() && drawn[b] == drawn[a]) ++b;
        candidates.clear();
        for (const int m : grid.members[drawn[a]])
          if (m != s) candidates.push_back(m);
        if (!candidates.empty()) {
          distances.resize(candidates.size());
          for (std::size_t k = 0; k < candidates.size(); ++k)
            distances[k] = std::abs(1.0 - static_cast<double>(normals[p].dot(normals[selected[candidates[k]]])));
          cumulative_weights(distances, options.sigma_normal, kNormalBins, cumulative);
          for (std::size_t k = a; k < b; ++k) {
            const int q = selected[candidates[draw(cumulative, rng.uniform())]];
            per_point[s].push_back({std::min(p, q), std::max(p, q)});
          }
        }
        a = b;
      }
    }
  });

  for (auto& list : per_point) result.pairs.insert(result.pairs.end(), list.begin(), list.end());
  const auto less = [](const PointPair& a, const PointPair& b) { return a.p != b.p ? a.p < b.p : a.q < b.q; };
  std::sort(result.pairs.begin(), result.pairs.end(), less);
  result.pairs.erase(std::unique(result.pairs.begin(), result.pairs.end()), result.pairs.end());
  if (result.pairs.size() > options.max_pairs) {
    SplitMix64 rng(detail::stream_seed(options.seed, ~0ull));
    for (std::size_t i = 0; i < options.max_pairs; ++i) {
      const std::size_t j = i + static_cast<std::size_t>(rng.uniform() * static_cast<double>(result.pairs.size() - i));
      std::swap(result.pairs[i], result.pairs[j]);
    }
    result.pairs.resize(options.max_pairs);
    std::sort(result.pairs.begin(), result.pairs.end(), less);
  }
  return result;
}

}  // namespace intrinsic::collection
