#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/SparseCore>

#include "intrinsic/core/image.hpp"
#include "intrinsic/core/large_buffer.hpp"

namespace intrinsic::collection::detail {

// A lower triangle by compressed columns (rows increasing within a column), in large buffers.
struct LowerColumns {
  LargeVector<int> start, row;
  LargeVector<double> value;
  int size() const { return static_cast<int>(start.size()) - 1; }
};

// A symmetric operator on a width x height pixel grid whose couplings reach at most two pixels
// in x and in y — the 5x5 neighbourhood that two pixels of one 3x3 matting window share.
// Stored as one coefficient array per stencil offset (13 of the 25: the diagonal and the
// offsets to larger pixel indices), so that applying it is a few streams over the image with
// no index arrays: coefficient(slot, i) couples pixel i with pixel i + offset(slot).
// Vectors of K channels are interleaved: value (pixel i, channel c) at [i·K + c].
template <typename Scalar>
class GridStencil {
 public:
  static constexpr int kSlots = 13;
  // Slot of the offset (dy, dx) for dy = 0, dx = 0..2 and dy = 1, 2, dx = -2..2.
  static constexpr int slot_of(int dy, int dx) { return dy == 0 ? dx : 3 + (dy - 1) * 5 + (dx + 2); }
  static constexpr int dy_of(int slot) { return slot < 3 ? 0 : 1 + (slot - 3) / 5; }
  static constexpr int dx_of(int slot) { return slot < 3 ? slot : (slot - 3) % 5 - 2; }

  GridStencil() = default;
  GridStencil(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  std::int64_t pixels() const { return static_cast<std::int64_t>(width_) * height_; }

  Scalar& coefficient(int slot, std::int64_t pixel) { return values_[slot][static_cast<std::size_t>(pixel)]; }
  Scalar coefficient(int slot, std::int64_t pixel) const { return values_[slot][static_cast<std::size_t>(pixel)]; }

  void scale(Scalar factor);
  void add_to_diagonal(Scalar value);

  // y(rows [row_begin, row_end)) (+)= S x over all K channels; x and y must not alias.
  template <int K>
  void multiply_rows(const double* x, double* y, int row_begin, int row_end, bool accumulate) const;
  // y = S x (or y += S x) over the whole grid, rows in parallel.
  template <int K>
  void multiply(const double* x, double* y, bool accumulate) const;

  // The lower triangle by columns (pixel i = x + y·width) plus `extra`, a lower triangle of the
  // same size, in one pass; and the same as an Eigen sparse matrix.
  LowerColumns lower_columns(const Eigen::SparseMatrix<double>& extra) const;
  Eigen::SparseMatrix<double> to_sparse_lower() const;
  Eigen::SparseMatrix<double> to_sparse_lower(const Eigen::SparseMatrix<double>& extra) const;

 private:
  int width_ = 0, height_ = 0;
  std::array<LargeVector<Scalar>, kSlots> values_;
};

// The matting Laplacian of a guide image as a stencil (see matting_laplacian()).
GridStencil<double> matting_laplacian_stencil(const ImageF& guide, double epsilon);

}  // namespace intrinsic::collection::detail
