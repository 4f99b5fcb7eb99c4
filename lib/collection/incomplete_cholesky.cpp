// The CG smoother's incomplete Cholesky factor (IncompleteFactor in spd_solve.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "intrinsic/core/error.hpp"
#include "spd_solve.hpp"

namespace intrinsic::collection::detail {

namespace {

// Lin & Moré's incomplete Cholesky ("Incomplete Cholesky factorizations with limited memory",
// SIAM J. Sci. Comput. 21, 1999) with no extra memory: column by column, left-looking, each
// column of L keeps as many entries as its column of A, the largest in magnitude of the ones
// the elimination produces (fill included); the diagonal of the later columns is updated with
// every computed entry before the dropping. A breakdown (a pivot ≤ 0) restarts with a larger
// diagonal shift.
class LinMoreFactorization {
 public:
  // The scaled matrix's lower triangle, the diagonal first in each column.
  explicit LinMoreFactorization(LowerColumns scaled) : matrix_(std::move(scaled)) {}

  // L by columns in factor() (diagonal first); false on a breakdown.
  bool factorize(double shift);
  const LowerColumns& factor() const { return factor_; }

 private:
  void queue(int column, int position);  // column's next row to update is at `position`

  LowerColumns matrix_, factor_;
  // Columns waiting to update a later column j, first-in first-out: head_[j], then next_[...].
  // A column waits in one queue at a time: that of the smallest row it has not yet updated.
  LargeVector<int> head_, tail_, next_, position_;
};

void LinMoreFactorization::queue(int column, int position) {
  const int end = factor_.start[static_cast<std::size_t>(column) + 1];
  if (position >= end) return;
  // Its smallest remaining row goes first.
  const auto rows = factor_.row.begin();
  const int smallest = static_cast<int>(std::min_element(rows + position, rows + end) - rows);
  std::swap(factor_.row[static_cast<std::size_t>(position)], factor_.row[static_cast<std::size_t>(smallest)]);
  std::swap(factor_.value[static_cast<std::size_t>(position)], factor_.value[static_cast<std::size_t>(smallest)]);
  position_[static_cast<std::size_t>(column)] = position;
  const int target = factor_.row[static_cast<std::size_t>(position)];
  next_[static_cast<std::size_t>(column)] = -1;
  if (head_[static_cast<std::size_t>(target)] < 0) head_[static_cast<std::size_t>(target)] = column;
  else next_[static_cast<std::size_t>(tail_[static_cast<std::size_t>(target)])] = column;
  tail_[static_cast<std::size_t>(target)] = column;
}

bool LinMoreFactorization::factorize(double shift) {
  const int n = matrix_.size();
  factor_ = matrix_;
  head_.assign(static_cast<std::size_t>(n), -1);
  tail_.assign(static_cast<std::size_t>(n), -1);
  next_.assign(static_cast<std::size_t>(n), -1);
  position_.assign(static_cast<std::size_t>(n), 0);
  const LargeVector<int>& start = matrix_.start;
  LargeVector<double> diagonal(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) diagonal[static_cast<std::size_t>(j)] = matrix_.value[static_cast<std::size_t>(start[j])] + shift;
  // Column j being computed: its rows and values, and slot[row], their index there or -1.
  LargeVector<int> slot(static_cast<std::size_t>(n), -1);
  std::vector<int> rows, order;
  std::vector<double> values;
  for (int j = 0; j < n; ++j) {
    const double pivot = diagonal[static_cast<std::size_t>(j)];
    if (!(pivot > 0.0)) return false;
    rows.clear();
    values.clear();
    const int first = start[static_cast<std::size_t>(j)], end = start[static_cast<std::size_t>(j) + 1];
    for (int e = first + 1; e < end; ++e) {
      slot[static_cast<std::size_t>(matrix_.row[static_cast<std::size_t>(e)])] = static_cast<int>(rows.size());
      rows.push_back(matrix_.row[static_cast<std::size_t>(e)]);
      values.push_back(matrix_.value[static_cast<std::size_t>(e)]);
    }
    // L(j+1:, j) = A(j+1:, j) − Σ_k L(j+1:, k) L(j, k) over the earlier columns k that reach row j.
    for (int k = head_[static_cast<std::size_t>(j)]; k >= 0;) {
      const int next = next_[static_cast<std::size_t>(k)];
      const int at = position_[static_cast<std::size_t>(k)];
      const double l_jk = factor_.value[static_cast<std::size_t>(at)];
      const int k_end = start[static_cast<std::size_t>(k) + 1];
      for (int e = at + 1; e < k_end; ++e) {
        const int r = factor_.row[static_cast<std::size_t>(e)];
        const double update = factor_.value[static_cast<std::size_t>(e)] * l_jk;
        int& s = slot[static_cast<std::size_t>(r)];
        if (s < 0) {
          s = static_cast<int>(rows.size());
          rows.push_back(r);
          values.push_back(-update);
        } else {
          values[static_cast<std::size_t>(s)] -= update;
        }
      }
      queue(k, at + 1);
      k = next;
    }
    const double root = std::sqrt(pivot);
    factor_.value[static_cast<std::size_t>(first)] = root;
    for (std::size_t e = 0; e < rows.size(); ++e) {
      values[e] /= root;
      diagonal[static_cast<std::size_t>(rows[e])] -= values[e] * values[e];
      slot[static_cast<std::size_t>(rows[e])] = -1;
    }
    // Keep the largest, as many as A's column has.
    const std::size_t keep = static_cast<std::size_t>(end - first - 1);
    order.resize(rows.size());
    std::iota(order.begin(), order.end(), 0);
    if (order.size() > keep)
      std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(), [&](int a, int b) {
        return std::abs(values[static_cast<std::size_t>(a)]) > std::abs(values[static_cast<std::size_t>(b)]);
      });
    for (std::size_t e = 0; e < keep; ++e) {
      factor_.row[static_cast<std::size_t>(first) + 1 + e] = rows[static_cast<std::size_t>(order[e])];
      factor_.value[static_cast<std::size_t>(first) + 1 + e] = values[static_cast<std::size_t>(order[e])];
    }
    queue(j, first + 1);
  }
  return true;
}

}  // namespace

void IncompleteFactor::compute(const SparseLower& lower) {
  require(lower.isCompressed(), "IncompleteFactor: the matrix must be compressed");
  const std::size_t n = static_cast<std::size_t>(lower.rows()), entries = static_cast<std::size_t>(lower.nonZeros());
  LowerColumns columns;
  columns.start.assign(lower.outerIndexPtr(), lower.outerIndexPtr() + n + 1);
  columns.row.assign(lower.innerIndexPtr(), lower.innerIndexPtr() + entries);
  columns.value.assign(lower.valuePtr(), lower.valuePtr() + entries);
  compute(std::move(columns));
}

void IncompleteFactor::compute(LowerColumns lower, double minimum_shift) {
  const int n = lower.size();
  // Scaling by the columns' norms, S = diag(‖a_j‖^-½), as Lin and Moré do: S A S has a diagonal
  // of order one whatever the weights of the terms.
  LargeVector<double> scale(static_cast<std::size_t>(n), 0.0);
  for (int j = 0; j < n; ++j)
    for (int e = lower.start[j]; e < lower.start[j + 1]; ++e) {
      const double v = lower.value[static_cast<std::size_t>(e)];
      scale[static_cast<std::size_t>(j)] += v * v;
      if (lower.row[static_cast<std::size_t>(e)] != j) scale[static_cast<std::size_t>(lower.row[static_cast<std::size_t>(e)])] += v * v;
    }
  for (double& s : scale) s = s > 0.0 ? 1.0 / std::sqrt(std::sqrt(s)) : 1.0;
  double smallest_diagonal = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    const int first = lower.start[j];
    if (first == lower.start[j + 1] || lower.row[static_cast<std::size_t>(first)] != j)
      throw Error("incomplete Cholesky: column " + std::to_string(j) + " has no diagonal entry");
    for (int e = first; e < lower.start[j + 1]; ++e)
      lower.value[static_cast<std::size_t>(e)] *= scale[static_cast<std::size_t>(j)] * scale[static_cast<std::size_t>(lower.row[static_cast<std::size_t>(e)])];
    smallest_diagonal = std::min(smallest_diagonal, lower.value[static_cast<std::size_t>(first)]);
  }
  LinMoreFactorization factorization(std::move(lower));
  constexpr double kFirstShift = 1e-3;
  constexpr int kTries = 10;
  double shift = std::max(minimum_shift, smallest_diagonal > 0.0 ? 0.0 : kFirstShift - smallest_diagonal);
  for (int attempt = 0;; ++attempt) {
    if (factorization.factorize(shift)) break;
    if (attempt + 1 == kTries) throw Error("incomplete Cholesky: breakdown with every diagonal shift tried");
    // Lin and Moré double the shift; a breakdown costs a factorisation up to its column, and with
    // dense points the photos took up to 7 tries (0 to 0.032). Fourfold: 4 tries, and a shift up
    // to 2x larger costs no CG iterations (facade, 10 photos at 640 px: 161 k dense points 3236 →
    // 3107 iterations, set-up 15.5 → 14.5 s; COLMAP model 1229 → 1253).
    shift = std::max(kFirstShift, 4.0 * shift);
  }
  shift_ = shift;

  // S⁻¹ L applied as (L Lᵀ)⁻¹ of the unscaled matrix, in single precision: by columns as
  // computed (rows of Lᵀ, for the backward solve) and by rows (for the forward solve).
  const LargeVector<int>& column_start = factorization.factor().start;
  const LargeVector<int>& factor_row = factorization.factor().row;
  const LargeVector<double>& factor_value = factorization.factor().value;
  const auto unscaled = [&](int e) {
    return factor_value[static_cast<std::size_t>(e)] / scale[static_cast<std::size_t>(factor_row[static_cast<std::size_t>(e)])];
  };
  inverse_diagonal_.resize(static_cast<std::size_t>(n));
  column_start_.assign(1, 0);
  column_index_.clear();
  column_value_.clear();
  column_index_.reserve(factor_row.size() - static_cast<std::size_t>(n));
  column_value_.reserve(column_index_.capacity());
  LargeVector<int> row_count(static_cast<std::size_t>(n) + 1, 0);
  for (int j = 0; j < n; ++j) {
    inverse_diagonal_[static_cast<std::size_t>(j)] = static_cast<float>(1.0 / unscaled(column_start[j]));
    for (int e = column_start[j] + 1; e < column_start[j + 1]; ++e) {
      column_index_.push_back(factor_row[static_cast<std::size_t>(e)]);
      column_value_.push_back(static_cast<float>(unscaled(e)));
      ++row_count[static_cast<std::size_t>(factor_row[static_cast<std::size_t>(e)]) + 1];
    }
    column_start_.push_back(static_cast<int>(column_index_.size()));
  }
  // The transpose by counting: each row's entries in increasing column order.
  row_start_.assign(row_count.begin(), row_count.end());
  std::partial_sum(row_start_.begin(), row_start_.end(), row_start_.begin());
  row_index_.resize(column_index_.size());
  row_value_.resize(column_value_.size());
  LargeVector<int> fill(row_start_.begin(), row_start_.end() - 1);
  for (int j = 0; j < n; ++j)
    for (int e = column_start_[j]; e < column_start_[j + 1]; ++e) {
      const int at = fill[static_cast<std::size_t>(column_index_[static_cast<std::size_t>(e)])]++;
      row_index_[static_cast<std::size_t>(at)] = j;
      row_value_[static_cast<std::size_t>(at)] = column_value_[static_cast<std::size_t>(e)];
    }
}

namespace {

// Row i of a triangular substitution with K values per unknown:
// x_i = (rhs_i - sum_e value_e x_index_e) * inverse_diagonal (the diagonal stored apart).
template <int K>
inline void substitute_row(int i, const double* rhs, const LargeVector<int>& start, const LargeVector<int>& index,
                           const LargeVector<float>& value, float inverse_diagonal, double* x) {
  std::array<double, K> sum;
  for (int k = 0; k < K; ++k) sum[k] = rhs[i * K + k];
  for (int e = start[static_cast<std::size_t>(i)]; e < start[static_cast<std::size_t>(i) + 1]; ++e) {
    const double v = value[static_cast<std::size_t>(e)];
    const double* xj = x + static_cast<std::ptrdiff_t>(index[static_cast<std::size_t>(e)]) * K;
    for (int k = 0; k < K; ++k) sum[k] -= v * xj[k];
  }
  for (int k = 0; k < K; ++k) x[i * K + k] = sum[k] * inverse_diagonal;
}

}  // namespace

template <int K>
void IncompleteFactor::solve(const double* b, double* x) const {
  const int n = static_cast<int>(inverse_diagonal_.size());
  for (int i = 0; i < n; ++i)  // L y = b
    substitute_row<K>(i, b, row_start_, row_index_, row_value_, inverse_diagonal_[static_cast<std::size_t>(i)], x);
  for (int i = n - 1; i >= 0; --i)  // Lᵀ x = y
    substitute_row<K>(i, x, column_start_, column_index_, column_value_, inverse_diagonal_[static_cast<std::size_t>(i)], x);
}

template void IncompleteFactor::solve<1>(const double*, double*) const;
template void IncompleteFactor::solve<3>(const double*, double*) const;

}  // namespace intrinsic::collection::detail
