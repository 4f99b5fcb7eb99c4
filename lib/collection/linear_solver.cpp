#include "intrinsic/collection/linear_solver.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <string>
#include <utility>

#include <dlfcn.h>

#include <Eigen/CholmodSupport>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "spd_solve.hpp"

namespace intrinsic::collection {

LinearSolverKind parse_linear_solver_kind(std::string_view name) {
  if (name == "auto") return LinearSolverKind::kAuto;
  if (name == "cholmod") return LinearSolverKind::kCholmod;
  if (name == "cg") return LinearSolverKind::kConjugateGradient;
  throw InvalidArgument("unknown linear solver '" + std::string(name) + "': expected auto, cholmod or cg");
}

void LinearSolverOptions::validate() const {
  require(cg_tolerance > 0.0 && cg_tolerance < 1.0, "LinearSolverOptions.cg_tolerance must be in (0, 1)");
  require(sweep_cg_tolerance > 0.0 && sweep_cg_tolerance < 1.0, "LinearSolverOptions.sweep_cg_tolerance must be in (0, 1)");
  require(init_cg_tolerance > 0.0 && init_cg_tolerance < 1.0, "LinearSolverOptions.init_cg_tolerance must be in (0, 1)");
  require(cg_max_iterations >= 1, "LinearSolverOptions.cg_max_iterations must be >= 1");
  require(coarse_spacing >= 2, "LinearSolverOptions.coarse_spacing must be >= 2");
  require(cell_spacing == 0 || cell_spacing >= 2, "LinearSolverOptions.cell_spacing must be 0 or >= 2");
  require(std::isfinite(cell_min_pairs_per_pixel) && cell_min_pairs_per_pixel >= 0.0,
          "LinearSolverOptions.cell_min_pairs_per_pixel must be >= 0");
}

namespace detail {

namespace {

// CHOLMOD's supernodal factorisation and solves run on BLAS and LAPACK, which the photos' threads
// call at once. Single-threaded OpenBLAS (Debian's libopenblas0-serial) is built without locks:
// concurrent calls corrupt each other's results (measured: the tests' systems "not positive
// definite", and CG diverging on the facade photos, only with two threads). Where that BLAS is
// the one loaded, CHOLMOD's calls take turns; other BLAS libraries run them concurrently.
std::unique_lock<std::mutex> blas_turn() {
  static const bool needs_turns = [] {
    // openblas_get_parallel(): 0 for a single-threaded build; absent in other BLAS libraries.
    const auto parallel = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
    return parallel != nullptr && parallel() == 0;
  }();
  static std::mutex mutex;
  return needs_turns ? std::unique_lock<std::mutex>(mutex) : std::unique_lock<std::mutex>();
}

// CHOLMOD's nested-dissection ordering runs METIS, which seeds and draws its random numbers
// through the C library's one rand() state. Two orderings at once drew from each other's
// sequence and got other orderings than alone (so other roundings: the facade's CG counts moved
// from run to run); orderings take turns, each then reseeding as when alone.
std::unique_lock<std::mutex> ordering_turn() {
  static std::mutex mutex;
  return std::unique_lock<std::mutex>(mutex);
}

}  // namespace

// Eigen's wrapper, with its factor in view for SinglePrecisionFactor.
class SupernodalLlt : public Eigen::CholmodSupernodalLLT<SparseLower, Eigen::Lower> {
 public:
  const cholmod_factor& factor() const { return *m_cholmodFactor; }
};

struct CholeskyFactor::Impl {
  SupernodalLlt llt;
  bool analysed = false;
  bool nested_dissection = false;
};

CholeskyFactor::CholeskyFactor(Ordering ordering) : impl_(std::make_unique<Impl>()) {
  impl_->nested_dissection = ordering == Ordering::kNestedDissection;
}
CholeskyFactor::~CholeskyFactor() = default;

void FactorBudget::reserve(std::size_t bytes, const std::string& what) {
  if (max_bytes_ == 0) return;
  const std::size_t before = used_.fetch_add(bytes);
  if (before + bytes <= max_bytes_) return;
  used_.fetch_sub(bytes);
  char text[200];
  std::snprintf(text, sizeof text,
                ": its sparse factor needs %.3g MB, which with the %.3g MB of factors already held passes the "
                "bound of %.3g MB",
                bytes / 1e6, before / 1e6, max_bytes_ / 1e6);
  throw Error(what + text);
}

void CholeskyFactor::factorize(const SparseLower& lower, FactorBudget* budget, const std::string& what) {
  const std::unique_lock<std::mutex> turn = blas_turn();
  if (!impl_->analysed) {
    // One ordering: CHOLMOD's default tries AMD and METIS, whose set-up dominates on the small
    // and mid-sized systems solved directly here.
    impl_->llt.cholmod().nmethods = 1;
    impl_->llt.cholmod().method[0].ordering = impl_->nested_dissection ? CHOLMOD_NESDIS : CHOLMOD_AMD;
    impl_->llt.cholmod().postorder = 1;
    const std::unique_lock<std::mutex> ordering =
        impl_->nested_dissection ? ordering_turn() : std::unique_lock<std::mutex>();
    impl_->llt.analyzePattern(lower);
    impl_->analysed = true;
    if (budget) {
      // The supernodal symbolic factor knows the sizes of its values and row indices.
      const cholmod_factor& symbolic = impl_->llt.factor();
      budget->reserve(symbolic.xsize * sizeof(double) + symbolic.ssize * sizeof(int), what);
    }
  }
  impl_->llt.factorize(lower);
  if (impl_->llt.info() != Eigen::Success)
    throw Error("CHOLMOD: the system matrix is not positive definite (" + std::to_string(lower.rows()) + " unknowns)");
}

Eigen::VectorXd CholeskyFactor::solve(const Eigen::VectorXd& rhs) const {
  const std::unique_lock<std::mutex> turn = blas_turn();
  return impl_->llt.solve(rhs);
}

SinglePrecisionFactor::SinglePrecisionFactor(const CholeskyFactor& factor) {
  const cholmod_factor& l = factor.impl_->llt.factor();
  if (!l.is_super || !l.is_ll || l.xtype != CHOLMOD_REAL || l.itype != CHOLMOD_INT)
    throw Error("SinglePrecisionFactor: a real supernodal LLᵀ factor with int indices expected");
  const auto* super = static_cast<const int*>(l.super);
  const auto* pi = static_cast<const int*>(l.pi);
  const auto* px = static_cast<const int*>(l.px);
  const auto* s = static_cast<const int*>(l.s);
  const auto* x = static_cast<const double*>(l.x);
  const auto* perm = static_cast<const int*>(l.Perm);
  const std::size_t n = l.n;
  permutation_.assign(perm, perm + n);
  rows_.assign(s, s + pi[l.nsuper]);
  std::size_t total = 0;
  for (std::size_t k = 0; k < l.nsuper; ++k) {
    Supernode node;
    node.first_column = super[k];
    node.columns = super[k + 1] - super[k];
    node.row_start = static_cast<std::size_t>(pi[k]);
    node.rows = pi[k + 1] - pi[k];
    node.values = total;
    total += static_cast<std::size_t>(node.rows) * node.columns;
    widest_ = std::max(widest_, node.rows);
    supernodes_.push_back(node);
  }
  values_.resize(total);
  for (std::size_t k = 0; k < supernodes_.size(); ++k) {
    const Supernode& node = supernodes_[k];
    std::copy(x + px[k], x + px[k] + static_cast<std::size_t>(node.rows) * node.columns, values_.begin() + node.values);
  }
}

namespace {

// Σ a[r]·b_j[r] for C vectors b_j at once, each in 8 partial sums, so that the additions do not
// each wait on the last (the compiler keeps a single sum's order, and so its latency); a's
// values are loaded once for all C.
template <int C>
std::array<double, C> dots(const float* a, const std::array<const double*, C>& b, int n) {
  std::array<std::array<double, 8>, C> partial{};
  int r = 0;
  for (; r + 8 <= n; r += 8)
    for (int k = 0; k < 8; ++k) {
      const double v = a[r + k];
      for (int j = 0; j < C; ++j) partial[j][k] += v * b[j][r + k];
    }
  std::array<double, C> sum;
  for (int j = 0; j < C; ++j) {
    const std::array<double, 8>& p = partial[j];
    sum[j] = ((p[0] + p[4]) + (p[1] + p[5])) + ((p[2] + p[6]) + (p[3] + p[7]));
    for (int t = r; t < n; ++t) sum[j] += static_cast<double>(a[t]) * b[j][t];
  }
  return sum;
}

}  // namespace

template <int C>
void SinglePrecisionFactor::solve_columns(double* const* columns, double* const* work) const {
  // L y = P b, supernode by supernode: its own columns by forward substitution, then the rows
  // below them, gathered by column and scattered back. Each value of L serves all C right-hand
  // sides; each one sees the operations of a solve of its own, in the same order.
  for (const Supernode& node : supernodes_) {
    const float* block = values_.data() + node.values;
    const int* rows = rows_.data() + node.row_start;
    const int below = node.rows - node.columns;
    std::array<double*, C> own, update;
    for (int j = 0; j < C; ++j) {
      own[j] = columns[j] + node.first_column;
      update[j] = work[j];
      std::fill(update[j], update[j] + below, 0.0);
    }
    for (int c = 0; c < node.columns; ++c) {
      const float* column = block + static_cast<std::size_t>(c) * node.rows;
      std::array<double, C> v;
      for (int j = 0; j < C; ++j) own[j][c] = v[j] = own[j][c] / column[c];
      for (int r = c + 1; r < node.columns; ++r) {
        const double l = column[r];
        for (int j = 0; j < C; ++j) own[j][r] -= l * v[j];
      }
      const float* lower = column + node.columns;
      for (int r = 0; r < below; ++r) {
        const double l = lower[r];
        for (int j = 0; j < C; ++j) update[j][r] += l * v[j];
      }
    }
    for (int j = 0; j < C; ++j)
      for (int r = 0; r < below; ++r) columns[j][rows[node.columns + r]] -= update[j][r];
  }
  // Lᵀ z = y, supernodes in reverse: the rows below first (already solved), then the own columns
  // by back substitution.
  for (auto node = supernodes_.rbegin(); node != supernodes_.rend(); ++node) {
    const float* block = values_.data() + node->values;
    const int* rows = rows_.data() + node->row_start;
    const int below = node->rows - node->columns;
    std::array<double*, C> own;
    std::array<const double*, C> solved;
    for (int j = 0; j < C; ++j) {
      own[j] = columns[j] + node->first_column;
      for (int r = 0; r < below; ++r) work[j][r] = columns[j][rows[node->columns + r]];
      solved[j] = work[j];
    }
    for (int c = node->columns - 1; c >= 0; --c) {
      const float* column = block + static_cast<std::size_t>(c) * node->rows;
      std::array<const double*, C> tail;
      for (int j = 0; j < C; ++j) tail[j] = own[j] + c + 1;
      const std::array<double, C> in_node = dots<C>(column + c + 1, tail, node->columns - c - 1);
      const std::array<double, C> in_rows_below = dots<C>(column + node->columns, solved, below);
      for (int j = 0; j < C; ++j) own[j][c] = (own[j][c] - (in_node[j] + in_rows_below[j])) / column[c];
    }
  }
}

void SinglePrecisionFactor::solve(Eigen::MatrixXd& b) const {
  const Eigen::Index n = static_cast<Eigen::Index>(permutation_.size()), count = b.cols();
  permuted_.resize(n, count);
  for (Eigen::Index k = 0; k < n; ++k) permuted_.row(k) = b.row(permutation_[static_cast<std::size_t>(k)]);
  gathered_.resize(widest_, count);
  // The preconditioner's three channels together; any other count a column at a time.
  Eigen::Index j = 0;
  if (count == 3) {
    const std::array<double*, 3> columns = {permuted_.col(0).data(), permuted_.col(1).data(), permuted_.col(2).data()};
    const std::array<double*, 3> work = {gathered_.col(0).data(), gathered_.col(1).data(), gathered_.col(2).data()};
    solve_columns<3>(columns.data(), work.data());
    j = 3;
  }
  for (; j < count; ++j) {
    double* column = permuted_.col(j).data();
    double* work = gathered_.col(j).data();
    solve_columns<1>(&column, &work);
  }
  for (Eigen::Index k = 0; k < n; ++k) b.row(permutation_[static_cast<std::size_t>(k)]) = permuted_.row(k);
}


namespace {

// The interpolation weights of one pixel: up to four coarse nodes with their hat weights.
struct PixelNodes {
  std::array<int, 4> node_x{}, node_y{};
  std::array<double, 4> weight{};
  int count = 0;
};

// Per pixel column (or row): the node before it and the fraction of the way to the next one.
struct AxisNodes {
  std::vector<int> node;
  std::vector<double> fraction;

  AxisNodes(int pixels, int spacing) : node(static_cast<std::size_t>(pixels)), fraction(node.size()) {
    for (int p = 0; p < pixels; ++p) {
      node[static_cast<std::size_t>(p)] = p / spacing;
      fraction[static_cast<std::size_t>(p)] = static_cast<double>(p - p / spacing * spacing) / spacing;
    }
  }
};

PixelNodes pixel_nodes(const AxisNodes& columns, const AxisNodes& rows, int x, int y) {
  const int i = columns.node[static_cast<std::size_t>(x)], j = rows.node[static_cast<std::size_t>(y)];
  const double fx = columns.fraction[static_cast<std::size_t>(x)], fy = rows.fraction[static_cast<std::size_t>(y)];
  PixelNodes nodes;
  const auto add = [&](int ni, int nj, double w) {
    if (w <= 0.0) return;  // also keeps the nodes past the last one out
    nodes.node_x[nodes.count] = ni;
    nodes.node_y[nodes.count] = nj;
    nodes.weight[nodes.count++] = w;
  };
  add(i, j, (1 - fx) * (1 - fy));
  add(i + 1, j, fx * (1 - fy));
  add(i, j + 1, (1 - fx) * fy);
  add(i + 1, j + 1, fx * fy);
  return nodes;
}

}  // namespace

SparseLower galerkin_coarse_matrix(const GridStencil<double>& stencil, const ImageF& guide, int spacing) {
  const int width = guide.width(), height = guide.height();
  const int nodes_x = (width - 1 + spacing - 1) / spacing + 1, nodes_y = (height - 1 + spacing - 1) / spacing + 1;
  const AxisNodes columns(width, spacing), rows(height, spacing);
  const auto model = [&](std::int64_t pixel) {  // (1, guide) at a pixel
    const float* c = guide.data() + pixel * 3;
    return Eigen::Vector4d(1.0, c[0], c[1], c[2]);
  };
  // The stencil part, node by node: block (a, b) for b within two nodes of a in x and y (a
  // stencil coupling reaches two pixels, which is at most two nodes away at any spacing).
  constexpr int kReach = 2, kSide = 2 * kReach + 1;
  using Block = Eigen::Matrix4d;
  LargeVector<Block> blocks(static_cast<std::size_t>(nodes_x) * nodes_y * kSide * kSide, Block::Zero());
  const auto block = [&](int ax, int ay, int bx, int by) -> Block& {
    return blocks[((static_cast<std::size_t>(ax) + static_cast<std::size_t>(ay) * nodes_x) * kSide + (by - ay + kReach)) *
                      kSide +
                  (bx - ax + kReach)];
  };
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::int64_t i = x + static_cast<std::int64_t>(y) * width;
      // Row i of S Π over the 5x5 nodes from node (cx, cy): the neighbours' nodes lie within
      // two nodes of the pixel's cell (at spacing 1, within two pixels).
      const int cx = x / spacing - 2, cy = y / spacing - 2;
      std::array<Eigen::Vector4d, kSide * kSide> row;
      row.fill(Eigen::Vector4d::Zero());
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= width || qy >= height) continue;
          const std::int64_t q = qx + static_cast<std::int64_t>(qy) * width;
          const bool forward = dy > 0 || (dy == 0 && dx >= 0);  // stored at the smaller pixel index
          const double coupling = forward ? stencil.coefficient(GridStencil<double>::slot_of(dy, dx), i)
                                          : stencil.coefficient(GridStencil<double>::slot_of(-dy, -dx), q);
          if (coupling == 0.0) continue;
          const PixelNodes nodes = pixel_nodes(columns, rows, qx, qy);
          const Eigen::Vector4d g = coupling * model(q);
          for (int n = 0; n < nodes.count; ++n)
            row[(nodes.node_x[n] - cx) + kSide * (nodes.node_y[n] - cy)] += nodes.weight[n] * g;
        }
      const PixelNodes nodes = pixel_nodes(columns, rows, x, y);
      const Eigen::Vector4d g = model(i);
      for (int n = 0; n < nodes.count; ++n) {
        const Eigen::Vector4d wg = nodes.weight[n] * g;
        for (int b = 0; b < kSide * kSide; ++b) {
          if (row[b].isZero()) continue;
          block(nodes.node_x[n], nodes.node_y[n], cx + b % kSide, cy + b / kSide).noalias() += wg * row[b].transpose();
        }
      }
    }
  LargeVector<Eigen::Triplet<double>> triplets;
  const auto unknown = [nodes_x](int nx, int ny, int m) { return 4 * (nx + ny * nodes_x) + m; };
  for (int ay = 0; ay < nodes_y; ++ay)
    for (int ax = 0; ax < nodes_x; ++ax)
      for (int by = std::max(0, ay - kReach); by <= std::min(nodes_y - 1, ay + kReach); ++by)
        for (int bx = std::max(0, ax - kReach); bx <= std::min(nodes_x - 1, ax + kReach); ++bx) {
          const Block& values = block(ax, ay, bx, by);
          for (int m = 0; m < 4; ++m)
            for (int k = 0; k < 4; ++k) {
              const int r = unknown(ax, ay, m), c = unknown(bx, by, k);
              if (r >= c && values(m, k) != 0.0) triplets.emplace_back(r, c, values(m, k));
            }
        }
  SparseLower coarse(4 * static_cast<Eigen::Index>(nodes_x) * nodes_y, 4 * static_cast<Eigen::Index>(nodes_x) * nodes_y);
  coarse.setFromTriplets(triplets.begin(), triplets.end());
  return coarse;
}

CellCorrection::CellCorrection(const ImageF& guide, int spacing)
    : width_(guide.width()),
      height_(guide.height()),
      spacing_(spacing),
      cells_x_((guide.width() + spacing - 1) / spacing),
      cells_y_((guide.height() + spacing - 1) / spacing),
      guide_(guide.values().begin(), guide.values().end()) {}

int CellCorrection::cell(std::int64_t pixel) const {
  const int x = static_cast<int>(pixel % width_), y = static_cast<int>(pixel / width_);
  return x / spacing_ + (y / spacing_) * cells_x_;
}

Eigen::Vector4d CellCorrection::model(std::int64_t pixel) const {
  const float* c = guide_.data() + pixel * 3;
  return Eigen::Vector4d(1.0, c[0], c[1], c[2]);
}

bool CellCorrection::factorize(const std::array<Eigen::MatrixXd, 3>& galerkin) {
  for (int c = 0; c < 3; ++c) {
    // A cell of one colour has dependent columns; a tiny ridge keeps the matrix definite (as
    // for the coarse grid's).
    Eigen::MatrixXd a = galerkin[c];
    a.diagonal().array() += 1e-9 * a.diagonal().cwiseAbs().maxCoeff();
    factors_[c].compute(a);
    if (factors_[c].info() != Eigen::Success) return false;
  }
  return true;
}

void CellCorrection::add(const double* residual, double* z) const {
  work_.resize(unknowns(), 3);
  // Πᵀr by rows of cells, each into its own cells; then each pixel from its cell, by rows.
  parallel_for(
      cells_y_,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t cy = first; cy < last; ++cy) {
          using Sums = Eigen::Matrix<double, 4, 3>;  // per model term and channel
          std::vector<Sums> sums(static_cast<std::size_t>(cells_x_), Sums::Zero());
          for (int y = static_cast<int>(cy) * spacing_; y < std::min(height_, static_cast<int>(cy + 1) * spacing_); ++y)
            for (int cx = 0; cx < cells_x_; ++cx) {
              Sums& sum = sums[static_cast<std::size_t>(cx)];
              for (int x = cx * spacing_; x < std::min(width_, (cx + 1) * spacing_); ++x) {
                const std::int64_t pixel = x + static_cast<std::int64_t>(y) * width_;
                const Eigen::Vector4d g = model(pixel);
                sum += g * Eigen::Map<const Eigen::RowVector3d>(residual + 3 * pixel);
              }
            }
          for (int cx = 0; cx < cells_x_; ++cx)
            for (int c = 0; c < 3; ++c)
              work_.col(c).segment<4>(4 * (cx + static_cast<int>(cy) * cells_x_)) =
                  sums[static_cast<std::size_t>(cx)].col(c);
        }
      },
      1);
  for (int c = 0; c < 3; ++c) work_.col(c) = factors_[c].solve(work_.col(c));
  parallel_for(
      height_,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t y = first; y < last; ++y) {
          const int cy = static_cast<int>(y) / spacing_;
          for (int cx = 0; cx < cells_x_; ++cx) {
            Eigen::Matrix<double, 4, 3> e;
            for (int c = 0; c < 3; ++c) e.col(c) = work_.col(c).segment<4>(4 * (cx + cy * cells_x_));
            for (int x = cx * spacing_; x < std::min(width_, (cx + 1) * spacing_); ++x) {
              const std::int64_t pixel = x + y * width_;
              Eigen::Map<Eigen::RowVector3d>(z + 3 * pixel) += model(pixel).transpose() * e;
            }
          }
        }
      },
      16);
}

Eigen::MatrixXd cell_galerkin_matrix(const GridStencil<double>& stencil, const CellCorrection& cells) {
  const int width = stencil.width(), height = stencil.height();
  Eigen::MatrixXd galerkin = Eigen::MatrixXd::Zero(cells.unknowns(), cells.unknowns());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::int64_t i = x + static_cast<std::int64_t>(y) * width;
      const Eigen::Vector4d gi = cells.model(i);
      const int ui = 4 * cells.cell(i);
      for (int slot = 0; slot < GridStencil<double>::kSlots; ++slot) {
        const double v = stencil.coefficient(slot, i);
        const int qx = x + GridStencil<double>::dx_of(slot), qy = y + GridStencil<double>::dy_of(slot);
        if (v == 0.0 || qx < 0 || qx >= width || qy >= height) continue;
        const std::int64_t j = qx + static_cast<std::int64_t>(qy) * width;
        const Eigen::Matrix4d block = v * gi * cells.model(j).transpose();
        const int uj = 4 * cells.cell(j);
        galerkin.block<4, 4>(ui, uj) += block;
        if (slot != 0) galerkin.block<4, 4>(uj, ui) += block.transpose();
      }
    }
  return galerkin;
}

TwoLevelPreconditioner::TwoLevelPreconditioner(const GridStencil<double>& stencil, const ImageF& guide,
                                               int spacing, const BlockOperator& system)
    : width_(guide.width()),
      height_(guide.height()),
      spacing_(spacing),
      nodes_x_((guide.width() - 1 + spacing - 1) / spacing + 1),
      nodes_y_((guide.height() - 1 + spacing - 1) / spacing + 1),
      guide_(guide.values().begin(), guide.values().end()) {
  const LowerColumns lower = stencil.lower_columns(SparseLower(stencil.pixels(), stencil.pixels()));
  smoother_.compute(lower);
  SparseLower coarse = galerkin_coarse_matrix(stencil, guide, spacing);
  // A node whose pixels are all black has dependent columns; a tiny ridge keeps the coarse
  // matrix definite without changing the correction elsewhere.
  const double ridge = 1e-9 * coarse.diagonal().cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < coarse.rows(); ++i) coarse.coeffRef(i, i) += ridge;
  CholeskyFactor factor(CholeskyFactor::Ordering::kNestedDissection);
  factor.factorize(coarse);
  coarse_ = SinglePrecisionFactor(factor);
  // The symmetric cycle is positive definite for smoother weights below 2/λ, λ the largest
  // eigenvalue of S⁻¹A. A factor far below A somewhere (λ ≫ 1: dense pair couplings, a heavy
  // grey term) smooths badly even when damped to that bound; a larger diagonal shift brings it
  // back (3 photos with dense true points at 640 px: λ up to 571, 8629 CG iterations damped,
  // 1829 refactorised). Estimates up to 4 are left alone: damping those on the facade photos
  // (λ 1.9–3.2 with the earlier factor) cost 15% more iterations.
  constexpr double kUndampedUpTo = 4.0;
  constexpr int kShiftRetries = 4;
  double largest = largest_smoothed_eigenvalue(system);
  for (int retry = 0; largest > kUndampedUpTo && retry < kShiftRetries; ++retry) {
    smoother_.compute(lower, std::max(1e-3, 4.0 * smoother_.shift()));
    largest = largest_smoothed_eigenvalue(system);
  }
  smoother_weight_ = largest > kUndampedUpTo ? kUndampedUpTo / largest : 1.0;
}

double TwoLevelPreconditioner::largest_smoothed_eigenvalue(const BlockOperator& system) const {
  // The largest eigenvalue of S⁻¹A over the channels by power iteration (an estimate from
  // below), from a fixed pseudo-random start.
  const std::int64_t n = static_cast<std::int64_t>(width_) * height_ * kChannels;
  std::vector<double> x(static_cast<std::size_t>(n)), ax(x.size()), y(x.size());
  std::uint64_t state = 0x9E3779B97F4A7C15ULL;
  for (double& v : x) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    v = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  }
  constexpr int kIterations = 10;
  double largest = 0.0;
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    system(x.data(), ax.data());
    smoother_.solve<kChannels>(ax.data(), y.data());
    const double x_ax = std::inner_product(x.begin(), x.end(), ax.begin(), 0.0);
    system(y.data(), ax.data());
    largest = std::inner_product(x.begin(), x.end(), ax.begin(), 0.0) / x_ax;  // (x, S⁻¹Ax)_A / (x, x)_A
    const double norm = std::sqrt(std::inner_product(y.begin(), y.end(), y.begin(), 0.0));
    for (std::int64_t i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = y[static_cast<std::size_t>(i)] / norm;
  }
  return largest;
}

template <int K>
void TwoLevelPreconditioner::coarse_correct(const double* residual, double* z) const {
  // Πᵀ residual in two passes: each pixel row into a row of nodes (the hat weights along x times
  // the model (1, guide)), then those rows into the node rows around them (the weights along y).
  // Each pixel's products are formed once, not once per node row it feeds.
  const double step = 1.0 / spacing_;
  const std::size_t row_size = static_cast<std::size_t>(nodes_x_) * 4 * K;  // per node, channel, model term
  row_work_.resize(static_cast<std::size_t>(height_) * row_size);
  parallel_for(
      height_,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t y = first; y < last; ++y) {
          double* row = row_work_.data() + static_cast<std::size_t>(y) * row_size;
          std::fill(row, row + row_size, 0.0);
          for (int x = 0; x < width_; ++x) {
            const int i = x / spacing_;
            const double fx = (x - i * spacing_) * step;
            const std::int64_t pixel = x + y * width_;
            const float* colour = guide_.data() + pixel * 3;
            const double* res = residual + pixel * K;
            for (int side = 0; side < 2; ++side) {
              const double w = side == 0 ? 1.0 - fx : fx;
              if (w == 0.0) continue;  // also keeps the node past the last one out
              double* e = row + static_cast<std::size_t>(i + side) * 4 * K;
              for (int k = 0; k < K; ++k) {
                const double wr = w * res[k];
                e[4 * k] += wr;
                for (int c = 0; c < 3; ++c) e[4 * k + 1 + c] += wr * colour[c];
              }
            }
          }
        }
      },
      16);
  coarse_work_.resize(4 * static_cast<Eigen::Index>(nodes_x_) * nodes_y_, K);
  parallel_for(
      nodes_y_,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t nj = first; nj < last; ++nj) {
          for (int k = 0; k < K; ++k)
            coarse_work_.col(k).segment(4 * nj * nodes_x_, 4 * static_cast<Eigen::Index>(nodes_x_)).setZero();
          const int y0 = std::max<int>(0, static_cast<int>(nj - 1) * spacing_ + 1);
          const int y1 = std::min<int>(height_, static_cast<int>(nj + 1) * spacing_);
          for (int y = y0; y < y1; ++y) {
            const int j = y / spacing_;
            const double fy = (y - j * spacing_) * step;
            const double wy = j == nj ? 1.0 - fy : fy;
            if (wy == 0.0) continue;
            const double* row = row_work_.data() + static_cast<std::size_t>(y) * row_size;
            for (int i = 0; i < nodes_x_; ++i)
              for (int k = 0; k < K; ++k) {
                double* e = coarse_work_.col(k).data() + 4 * (nj * nodes_x_ + i);
                const double* h = row + (static_cast<std::size_t>(i) * K + k) * 4;
                for (int m = 0; m < 4; ++m) e[m] += wy * h[m];
              }
          }
        }
      },
      1);
  coarse_.solve(coarse_work_);
  // z += Π e, per pixel row: the two node rows around it blended first (the weights along y),
  // then each pixel from the two nodes around it along the row.
  parallel_for(
      height_,
      [&](std::int64_t first, std::int64_t last) {
        std::vector<double> row(row_size);
        for (std::int64_t y = first; y < last; ++y) {
          const int j = static_cast<int>(y) / spacing_;
          const double fy = (static_cast<int>(y) - j * spacing_) * step;
          for (int i = 0; i < nodes_x_; ++i)
            for (int k = 0; k < K; ++k) {
              const double* below = coarse_work_.col(k).data() + 4 * (i + j * nodes_x_);
              double* blended = row.data() + (static_cast<std::size_t>(i) * K + k) * 4;
              for (int m = 0; m < 4; ++m) blended[m] = (1.0 - fy) * below[m];
              if (fy == 0.0) continue;  // the next node row may not exist
              const double* above = below + 4 * nodes_x_;
              for (int m = 0; m < 4; ++m) blended[m] += fy * above[m];
            }
          for (int x = 0; x < width_; ++x) {
            const int i = x / spacing_;
            const double fx = (x - i * spacing_) * step;
            const std::int64_t pixel = x + y * width_;
            const float* colour = guide_.data() + pixel * 3;
            for (int k = 0; k < K; ++k) {
              const auto model = [&](int node) {
                const double* e = row.data() + (static_cast<std::size_t>(node) * K + k) * 4;
                return e[0] + colour[0] * e[1] + colour[1] * e[2] + colour[2] * e[3];
              };
              z[pixel * K + k] += (1.0 - fx) * model(i) + (fx == 0.0 ? 0.0 : fx * model(i + 1));
            }
          }
        }
      },
      16);
}

void TwoLevelPreconditioner::apply(const BlockOperator& system, const double* r, double* z,
                                   const CellCorrection* cells) const {
  // Smooth, correct the remaining residual on the coarse grid, smooth again: each stage acts on
  // what the previous one left, where the additive form sums independent corrections (on the
  // facade photos at 320 px this cuts CG iterations ~5x for ~2x the cost of one application).
  const std::int64_t size = static_cast<std::int64_t>(width_) * height_ * kChannels;
  work_.resize(static_cast<std::size_t>(size));
  const auto residual = [&] {  // work_ = r − A z
    system(z, work_.data());
    for (std::int64_t i = 0; i < size; ++i) work_[static_cast<std::size_t>(i)] = r[i] - work_[static_cast<std::size_t>(i)];
  };
  smoother_.solve<kChannels>(r, z);
  if (smoother_weight_ != 1.0)
    for (std::int64_t i = 0; i < size; ++i) z[i] *= smoother_weight_;
  residual();
  coarse_correct<kChannels>(work_.data(), z);
  if (cells) cells->add(work_.data(), z);
  residual();
  smoother_.solve<kChannels>(work_.data(), work_.data());
  for (std::int64_t i = 0; i < size; ++i) z[i] += smoother_weight_ * work_[static_cast<std::size_t>(i)];
}

void multiply_lower(const SparseLower& lower, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.noalias() = lower.selfadjointView<Eigen::Lower>() * x;
}

std::string describe_no_convergence(const CgResult& result, int max_iterations, double tolerance) {
  char text[160];
  std::snprintf(text, sizeof text, "conjugate gradients reached the iteration limit (%d) at relative residual %.2g (tolerance %.2g)",
                max_iterations, result.relative_residual, tolerance);
  return text;
}

template <int K>
CgResult conjugate_gradient(const BlockOperator& multiply, const BlockOperator& preconditioner,
                            const Eigen::VectorXd& b, Eigen::VectorXd& x, double tolerance, int max_iterations) {
  const Eigen::Index size = b.size();
  using Values = std::array<double, K>;
  // Per-channel dot products of interleaved vectors.
  const auto dot = [size](const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    Values sum{};
    for (Eigen::Index i = 0; i < size; i += K)
      for (int k = 0; k < K; ++k) sum[k] += u[i + k] * v[i + k];
    return sum;
  };
  Eigen::VectorXd r(size), ap(size), z(size), p(size);
  multiply(x.data(), ap.data());
  r = b - ap;
  std::array<bool, K> done{};
  Values threshold;
  const Values b_square = dot(b, b);
  Values r_square = dot(r, r);
  for (int k = 0; k < K; ++k) {
    threshold[k] = tolerance * std::sqrt(b_square[k]);
    if (b_square[k] == 0.0) {
      for (Eigen::Index i = k; i < size; i += K) x[i] = 0.0;
      r_square[k] = 0.0;
    }
  }
  const auto update_done = [&] {
    bool all = true;
    for (int k = 0; k < K; ++k) {
      if (!done[k] && r_square[k] <= threshold[k] * threshold[k]) {
        done[k] = true;
        // A finished system's residual is zeroed so that the shared products leave it alone.
        for (Eigen::Index i = k; i < size; i += K) r[i] = 0.0;
      }
      all = all && done[k];
    }
    return all;
  };
  CgResult result;
  if (update_done()) return result;
  preconditioner(r.data(), z.data());
  p = z;
  Values rz = dot(r, z);
  long& iterations = result.iterations;
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    multiply(p.data(), ap.data());
    const Values pap = dot(p, ap);
    Values alpha{};
    for (int k = 0; k < K; ++k)
      if (!done[k]) {
        alpha[k] = rz[k] / pap[k];
        ++iterations;
      }
    r_square = Values{};
    for (Eigen::Index i = 0; i < size; i += K)
      for (int k = 0; k < K; ++k) {
        x[i + k] += alpha[k] * p[i + k];
        r[i + k] -= alpha[k] * ap[i + k];
        r_square[k] += r[i + k] * r[i + k];
      }
    if (update_done()) return result;
    preconditioner(r.data(), z.data());
    const Values rz_next = dot(r, z);
    Values beta{};
    for (int k = 0; k < K; ++k)
      if (!done[k]) beta[k] = rz_next[k] / rz[k];
    for (Eigen::Index i = 0; i < size; i += K)
      for (int k = 0; k < K; ++k) p[i + k] = z[i + k] + beta[k] * p[i + k];
    rz = rz_next;
  }
  // The iteration limit: x is the last iterate. The residual r is the recurrence's, zeroed in
  // the systems that finished.
  result.converged = false;
  for (int k = 0; k < K; ++k)
    if (!done[k] && b_square[k] > 0.0)
      result.relative_residual = std::max(result.relative_residual, std::sqrt(r_square[k] / b_square[k]));
  return result;
}

template CgResult conjugate_gradient<1>(const BlockOperator&, const BlockOperator&, const Eigen::VectorXd&,
                                        Eigen::VectorXd&, double, int);
template CgResult conjugate_gradient<3>(const BlockOperator&, const BlockOperator&, const Eigen::VectorXd&,
                                        Eigen::VectorXd&, double, int);

SpdSolver::SpdSolver(SparseLower lower, const LinearSolverOptions& options)
    : lower_(std::move(lower)), options_(options), is_direct_(options.direct(static_cast<std::size_t>(lower_.rows()))) {
  if (is_direct_) direct_.factorize(lower_);
  else preconditioner_.compute(lower_);
}

void SpdSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  if (is_direct_) {
    x = direct_.solve(b);
    return;
  }
  const CgResult cg = conjugate_gradient<1>(
      [&](const double* in, double* out) {
        const Eigen::Map<const Eigen::VectorXd> v(in, lower_.rows());
        Eigen::Map<Eigen::VectorXd>(out, lower_.rows()).noalias() = lower_.selfadjointView<Eigen::Lower>() * v;
      },
      [&](const double* r, double* z) { preconditioner_.solve<1>(r, z); }, b, x, options_.cg_tolerance,
      options_.cg_max_iterations);
  cg_iterations_ += cg.iterations;
  if (!cg.converged)
    termination_.merge({TerminationType::kNoConvergence,
                        describe_no_convergence(cg, options_.cg_max_iterations, options_.cg_tolerance)});
}

}  // namespace detail
}  // namespace intrinsic::collection
