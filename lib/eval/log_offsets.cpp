#include "log_offsets.hpp"

#include <Eigen/QR>

namespace intrinsic::eval::detail {

LogOffsetProblem::LogOffsetProblem(int unknowns)
    : normal_(Eigen::MatrixXd::Zero(unknowns, unknowns)), rhs_(Eigen::VectorXd::Zero(unknowns)) {}

// Setting the derivative by s_k of Σ_(k in g) Σ_c (l_kc + s_k − mean)² to zero (the mean's
// own derivative cancels, as deviations from a mean sum to zero) gives, per group of n members,
//   Σ_(k' in g) C·(δ_kk' − 1/n)·s_k' = −Σ_c (l_kc − mean_c l).
void LogOffsetProblem::add_group(std::span<const int> members, std::span<const float> values,
                                 int channels) {
  const auto n = static_cast<double>(members.size());
  for (int c = 0; c < channels; ++c) {
    double mean = 0.0;
    for (std::size_t k = 0; k < members.size(); ++k) mean += values[k * channels + c];
    mean /= n;
    for (std::size_t k = 0; k < members.size(); ++k) rhs_[members[k]] -= values[k * channels + c] - mean;
  }
  for (const int a : members) {
    normal_(a, a) += channels;
    for (const int b : members) normal_(a, b) -= channels / n;
  }
}

// For two members the group equations are C/2·(s_i − s_j) = −Σ_c (l_i − l_j)/2, and the
// mirror image for j.
void LogOffsetProblem::add_pairs(int i, int j, double count_times_channels, double difference_sum) {
  const double w = 0.5 * count_times_channels;
  normal_(i, i) += w;
  normal_(j, j) += w;
  normal_(i, j) -= w;
  normal_(j, i) -= w;
  rhs_[i] -= 0.5 * difference_sum;
  rhs_[j] += 0.5 * difference_sum;
}

std::vector<double> LogOffsetProblem::solve() const {
  // The Laplacian is singular (a constant added to connected offsets changes nothing); the
  // complete orthogonal decomposition gives the minimum-norm solution.
  const Eigen::VectorXd s = normal_.completeOrthogonalDecomposition().solve(rhs_);
  return {s.data(), s.data() + s.size()};
}

}  // namespace intrinsic::eval::detail
