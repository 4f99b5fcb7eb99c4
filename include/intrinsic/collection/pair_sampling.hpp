#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace intrinsic::collection {

// Candidate pairs of points (Laffont et al. 2012, Sec. 4.2, "Geometric criterion", Algorithm 1).
struct PairSamplingOptions {
  int target_cells = 1000;                // non-empty grid cells wanted (the paper: ~10^3)
  double sigma_3d_fraction = 0.2;         // σ_3D as a fraction of the scene extent
  double sigma_normal = 0.3;              // σ_n on d_n = |1 − n(p)·n(q)| (eq. 5)
  int candidates_per_point = 30;          // N
  std::size_t max_pairs = 1'500'000;      // cap on distinct candidate pairs
  std::uint64_t seed = 1;                 // the sampling is deterministic given the seed

  void validate() const;  // throws InvalidArgument naming the bad field
};

struct PointPair {
  int p = 0;  // point indices, p < q
  int q = 0;
  friend bool operator==(const PointPair&, const PointPair&) = default;
};

struct PairSamplingResult {
  std::vector<PointPair> pairs;  // distinct, sorted by (p, q)
  int grid_cells = 0;            // non-empty cells
  double cell_size = 0.0;
  double scene_extent = 0.0;     // the diagonal of the points' 1st-99th percentile box
};

// For each point p of `selected` (indices into positions/normals), N partners are drawn in two
// steps of Algorithm 1: cells by their centre's distance d_3D to p's cell with probability
// exp(−d²/2σ_3D²) / f(d), where f is a Gaussian kernel density estimate (KernelDensity) of the
// distances to all non-empty cells; then, within each drawn cell, as many points as drawn there
// by d_n with
// exp(−d_n²/2σ_n²) / f_n(d_n) (f_n the same estimate over the cell's points), with replacement.
// Both draws use inversion sampling. N is lowered to keep N·|selected| near max_pairs; the
// distinct pairs are then capped at max_pairs by a seeded random subset. The grid has cubic
// cells whose size is searched so that the non-empty count is near target_cells.
PairSamplingResult sample_candidate_pairs(std::span<const Eigen::Vector3f> positions,
                                          std::span<const Eigen::Vector3f> normals, std::span<const int> selected,
                                          const PairSamplingOptions& options = {});

// A Gaussian kernel density estimate f(d) = 1/(n h) Σ_i φ((d − d_i)/h) with Silverman's bandwidth
// h = (4/(3n))^(1/5) σ̂ (σ̂ the samples' standard deviation; Matlab's ksdensity, which the paper
// uses, takes the same rule), binned: the samples are counted into `bins` equal bins over their
// range, the estimate is evaluated at the bin centres from the counts, and linearly interpolated
// between them. All samples equal: h is 1e-3 of |value| (or 1e-9), so the density is finite.
class KernelDensity {
 public:
  KernelDensity(std::span<const double> samples, int bins);
  double operator()(double d) const;
  double bandwidth() const { return bandwidth_; }

 private:
  double low_ = 0.0;
  double step_ = 1.0;
  double bandwidth_ = 1.0;
  std::vector<double> density_;  // at bin centres low_ + (i + 0.5) step_
};

}  // namespace intrinsic::collection
