#include "grid_stencil.hpp"

#include <algorithm>
#include <cstring>
#include <utility>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::collection::detail {

template <typename Scalar>
GridStencil<Scalar>::GridStencil(int width, int height) : width_(width), height_(height) {
  for (auto& v : values_) v.assign(static_cast<std::size_t>(width) * height, Scalar(0));
}

template <typename Scalar>
void GridStencil<Scalar>::scale(Scalar factor) {
  for (auto& slot : values_)
    for (Scalar& v : slot) v *= factor;
}

template <typename Scalar>
void GridStencil<Scalar>::add_to_diagonal(Scalar value) {
  for (Scalar& v : values_[0]) v += value;
}

namespace {

using intrinsic::detail::Lanes;

// Lane t of the m-th vector of W doubles over W pixels' K interleaved channels belongs to pixel
// (m W + t) / K: `lanes` (one value per pixel) spread to match.
template <int W, int K, int M, std::size_t... T>
[[gnu::always_inline]] inline void spread(const typename Lanes<W>::Doubles& lanes, typename Lanes<W>::Doubles& out,
                                          std::index_sequence<T...>) {
  out = __builtin_shufflevector(lanes, lanes, static_cast<int>((M * W + T) / K)...);
}

// W coefficients from p as doubles. (Built lane by lane from an index pack: for float
// coefficients GCC makes one vcvtps2pd of this, but two halves and a vinsertf128 of
// __builtin_convertvector.)
template <typename Doubles, typename Scalar, std::size_t... T>
[[gnu::always_inline]] inline void load_lanes(const Scalar* p, Doubles& out, std::index_sequence<T...>) {
  out = Doubles{static_cast<double>(p[T])...};
}

// sum[M] += the coefficients v spread to vector M times vector M of the neighbours' channels at
// `in`, for every M < K.
template <int W, int K, int... M>
[[gnu::always_inline]] inline void add_coupling(const typename Lanes<W>::Doubles& v, const double* in,
                                                std::array<typename Lanes<W>::Doubles, K>& sum,
                                                std::integer_sequence<int, M...>) {
  using Doubles = typename Lanes<W>::Doubles;
  const auto add_vector = [&](auto m) {
    Doubles neighbours, spread_v;
    std::memcpy(&neighbours, in + m.value * W, sizeof neighbours);
    spread<W, K, m.value>(v, spread_v, std::make_index_sequence<W>{});
    sum[m.value] += spread_v * neighbours;
  };
  (add_vector(std::integral_constant<int, M>{}), ...);
}

// y (+)= S x at the interior pixels [first, first + count) of a row (all 25 neighbours inside
// the grid, count a multiple of W), W pixels at a time. Each pixel's couplings are summed in
// the order of the scalar loop in multiply_rows, so both give the same bits.
template <int W, int K, typename Scalar>
[[gnu::always_inline]] inline void interior_lanes(const std::array<const Scalar*, 13>& c,
                                                  const std::array<std::int64_t, 13>& offset, const double* x, double* y,
                                                  std::int64_t first, std::int64_t count, bool accumulate) {
  using Doubles = typename Lanes<W>::Doubles;
  for (std::int64_t i = first; i < first + count; i += W) {
    std::array<Doubles, K> sum;
    for (int m = 0; m < K; ++m) {
      if (accumulate)
        std::memcpy(&sum[m], y + i * K + m * W, sizeof(Doubles));
      else
        sum[m] = Doubles{};
    }
    const auto add = [&](const Scalar* coefficients, std::int64_t neighbour) {
      Doubles v;
      load_lanes(coefficients, v, std::make_index_sequence<W>{});
      add_coupling<W, K>(v, x + neighbour * K, sum, std::make_integer_sequence<int, K>{});
    };
    for (int s = 0; s < 13; ++s) {
      add(c[s] + i, i + offset[s]);
      if (s != 0) add(c[s] + i - offset[s], i - offset[s]);
    }
    for (int m = 0; m < K; ++m) std::memcpy(y + i * K + m * W, &sum[m], sizeof(Doubles));
  }
}

// Pixels per step: 4 doubles fill an AVX2 register, 2 an SSE2 one.
constexpr int kAvx2Lanes = 4, kBaselineLanes = 2;

template <int K, typename Scalar>
void interior_baseline(const std::array<const Scalar*, 13>& c, const std::array<std::int64_t, 13>& offset,
                       const double* x, double* y, std::int64_t first, std::int64_t count, bool accumulate) {
  interior_lanes<kBaselineLanes, K>(c, offset, x, y, first, count, accumulate);
}
template <int K, typename Scalar>
INTRINSIC_TARGET_AVX2 void interior_avx2(const std::array<const Scalar*, 13>& c,
                                         const std::array<std::int64_t, 13>& offset, const double* x, double* y,
                                         std::int64_t first, std::int64_t count, bool accumulate) {
  interior_lanes<kAvx2Lanes, K>(c, offset, x, y, first, count, accumulate);
}

}  // namespace

template <typename Scalar>
template <int K>
void GridStencil<Scalar>::multiply_rows(const double* x, double* y, int row_begin, int row_end, bool accumulate) const {
  const std::int64_t w = width_;
  std::array<std::int64_t, kSlots> offset;
  std::array<const Scalar*, kSlots> c;
  for (int s = 0; s < kSlots; ++s) {
    offset[s] = dy_of(s) * w + dx_of(s);
    c[s] = values_[s].data();
  }
  // One output pixel at a time, its 25 couplings summed in registers: coefficient(s, i) couples
  // i with i + offset(s), coefficient(s, i − offset(s)) couples i with i − offset(s).
  const auto pixel = [&](std::int64_t i, auto valid) {
    std::array<double, K> sum;
    for (int k = 0; k < K; ++k) sum[k] = accumulate ? y[i * K + k] : 0.0;
    for (int s = 0; s < kSlots; ++s) {
      if (valid(s, 1)) {
        const double v = c[s][i];
        const double* in = x + (i + offset[s]) * K;
        for (int k = 0; k < K; ++k) sum[k] += v * in[k];
      }
      if (s != 0 && valid(s, -1)) {
        const double v = c[s][i - offset[s]];
        const double* in = x + (i - offset[s]) * K;
        for (int k = 0; k < K; ++k) sum[k] += v * in[k];
      }
    }
    for (int k = 0; k < K; ++k) y[i * K + k] = sum[k];
  };
  // Interior pixels in vector lanes.
  const bool avx2 = intrinsic::detail::use_avx2();
  const auto interior = avx2 ? &interior_avx2<K, Scalar> : &interior_baseline<K, Scalar>;
  const int lanes = avx2 ? kAvx2Lanes : kBaselineLanes;
  for (int row = row_begin; row < row_end; ++row) {
    const std::int64_t first = row * w;
    int column = 0;
    const auto checked = [&](int s, int sign) {
      const int nx = column + sign * dx_of(s), ny = row + sign * dy_of(s);
      return nx >= 0 && nx < width_ && ny >= 0 && ny < height_;
    };
    const bool interior_row = row >= 2 && row + 2 < height_;
    for (; column < std::min(2, width_); ++column) pixel(first + column, checked);
    if (interior_row) {
      const int vectorised = std::max(0, width_ - 4) / lanes * lanes;
      interior(c, offset, x, y, first + column, vectorised, accumulate);
      column += vectorised;
      for (; column + 2 < width_; ++column) pixel(first + column, [](int, int) { return true; });
    }
    for (; column < width_; ++column) pixel(first + column, checked);
  }
}

template <typename Scalar>
template <int K>
void GridStencil<Scalar>::multiply(const double* x, double* y, bool accumulate) const {
  constexpr int kRows = 16;
  parallel_for(
      height_,
      [&](std::int64_t first, std::int64_t last) {
        multiply_rows<K>(x, y, static_cast<int>(first), static_cast<int>(last), accumulate);
      },
      kRows);
}

template <typename Scalar>
Eigen::SparseMatrix<double> GridStencil<Scalar>::to_sparse_lower() const {
  return to_sparse_lower(Eigen::SparseMatrix<double>(pixels(), pixels()));
}

template <typename Scalar>
LowerColumns GridStencil<Scalar>::lower_columns(const Eigen::SparseMatrix<double>& extra) const {
  const std::int64_t n = pixels();
  require(extra.rows() == n && extra.cols() == n, "GridStencil::lower_columns: the extra matrix must be pixels x pixels");
  LowerColumns lower;
  lower.start.assign(static_cast<std::size_t>(n) + 1, 0);
  lower.row.reserve(static_cast<std::size_t>(n) * kSlots + static_cast<std::size_t>(extra.nonZeros()));
  lower.value.reserve(lower.row.capacity());
  const auto append = [&](std::int64_t row, double v) {
    lower.row.push_back(static_cast<int>(row));
    lower.value.push_back(v);
  };
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x) {
      const std::int64_t column = x + static_cast<std::int64_t>(y) * width_;
      Eigen::SparseMatrix<double>::InnerIterator more(extra, column);
      // The slots' rows increase with the slot (a row-major grid), as a compressed column's do.
      for (int s = 0; s < kSlots; ++s) {
        const int dy = dy_of(s), dx = dx_of(s);
        if (x + dx < 0 || x + dx >= width_ || y + dy >= height_) continue;
        const std::int64_t row = column + dx + static_cast<std::int64_t>(dy) * width_;
        for (; more && more.row() < row; ++more) {
          require(more.row() >= column, "GridStencil::lower_columns: the extra matrix must be lower triangular");
          append(more.row(), more.value());
        }
        double v = values_[s][static_cast<std::size_t>(column)];
        if (more && more.row() == row) {
          v += more.value();
          ++more;
        }
        append(row, v);
      }
      for (; more; ++more) append(more.row(), more.value());
      lower.start[static_cast<std::size_t>(column) + 1] = static_cast<int>(lower.row.size());
    }
  return lower;
}

template <typename Scalar>
Eigen::SparseMatrix<double> GridStencil<Scalar>::to_sparse_lower(const Eigen::SparseMatrix<double>& extra) const {
  const LowerColumns lower = lower_columns(extra);
  const std::int64_t n = pixels();
  return Eigen::Map<const Eigen::SparseMatrix<double>>(n, n, static_cast<Eigen::Index>(lower.row.size()),
                                                       lower.start.data(), lower.row.data(), lower.value.data());
}

template class GridStencil<double>;
template void GridStencil<double>::multiply<1>(const double*, double*, bool) const;
template void GridStencil<double>::multiply<3>(const double*, double*, bool) const;

}  // namespace intrinsic::collection::detail
