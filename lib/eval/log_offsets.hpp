#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

namespace intrinsic::eval::detail {

// The least-squares log offsets s_k (one per frame or photo) that make groups of log values
// agree: min_s Σ_groups Σ_(k in group) Σ_c (l_kc + s_k − mean_group,c(l + s))².
// The normal equations are a graph Laplacian; the minimum-norm solution has mean zero over
// every set of unknowns that groups connect, and 0 for unknowns in no group.
class LogOffsetProblem {
 public:
  explicit LogOffsetProblem(int unknowns);

  // One group: member k has `channels` log values at values[k·channels + c].
  void add_group(std::span<const int> members, std::span<const float> values, int channels);
  // `count` two-member groups {i, j} whose per-channel differences l_i − l_j sum to
  // `difference_sum` (over groups and channels); the same as add_group on each of them.
  void add_pairs(int i, int j, double count_times_channels, double difference_sum);

  std::vector<double> solve() const;

 private:
  Eigen::MatrixXd normal_;
  Eigen::VectorXd rhs_;
};

}  // namespace intrinsic::eval::detail
