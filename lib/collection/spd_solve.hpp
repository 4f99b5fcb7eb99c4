#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "grid_stencil.hpp"
#include "intrinsic/collection/linear_solver.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/termination.hpp"

namespace intrinsic::collection::detail {

// Symmetric positive-definite sparse matrices are stored as their lower triangle.
using SparseLower = Eigen::SparseMatrix<double>;

// Vectors of K channels over n pixels are Eigen::VectorXd of size n·K, interleaved: value
// (pixel i, channel c) at [i·K + c], so that every matrix entry read serves all K channels.

// A bound on the bytes of the sparse factors held at once (0: none), shared by the photos'
// systems (LinearSolverOptions::max_factor_bytes). Thread-safe.
class FactorBudget {
 public:
  explicit FactorBudget(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  // Reserves `bytes` for `what`, or throws Error naming it, its size and the bound.
  void reserve(std::size_t bytes, const std::string& what);

 private:
  std::size_t max_bytes_;
  std::atomic<std::size_t> used_{0};
};

// An exact sparse Cholesky factor (CHOLMOD supernodal). The symbolic analysis of the first
// matrix is kept: later matrices with the same pattern are factorised numerically only.
class CholeskyFactor {
 public:
  // AMD suits the photos' systems with long-range pair couplings; CHOLMOD's nested dissection
  // fills the preconditioner's coarse-grid matrix (a wide 2-D stencil) less: on a 640x480 photo
  // at spacing 8, 5.9M entries in L against AMD's 6.5M, 2.5·10⁹ flops against 3.2·10⁹.
  enum class Ordering { kAmd, kNestedDissection };
  explicit CholeskyFactor(Ordering ordering = Ordering::kAmd);
  ~CholeskyFactor();
  CholeskyFactor(const CholeskyFactor&) = delete;
  CholeskyFactor& operator=(const CholeskyFactor&) = delete;

  // With a budget, the factor's size (known from the symbolic analysis) is reserved from it
  // before the numeric factorisation allocates the factor: past the bound, Error naming `what`.
  void factorize(const SparseLower& lower, FactorBudget* budget = nullptr, const std::string& what = {});
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const;

 private:
  friend class SinglePrecisionFactor;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A CholeskyFactor's supernodal L (L Lᵀ = P A Pᵀ) copied in single precision, for the many
// solves of the two-level preconditioner's coarse grid. There CHOLMOD's own solve spent most of
// its time in BLAS calls on blocks of three right-hand sides (2 photos at 640 px: 14% of the
// run, 9.6% in dgemm; this solve: 5%); these loops take each supernode's rows as contiguous
// arrays, one per right-hand side, and read half the bytes. Sums are in double precision.
class SinglePrecisionFactor {
 public:
  SinglePrecisionFactor() = default;
  explicit SinglePrecisionFactor(const CholeskyFactor& factor);
  // Replaces each column of b by A⁻¹ times it. One solve at a time (the work buffers are shared).
  void solve(Eigen::MatrixXd& b) const;

 private:
  // solve() on C columns of the permuted right-hand sides, with C work arrays of widest_.
  template <int C>
  void solve_columns(double* const* columns, double* const* work) const;

  struct Supernode {
    int first_column = 0, columns = 0;  // L's columns first_column .. + columns
    int rows = 0;                       // its rows in rows_, from row_start; its own columns first
    std::size_t row_start = 0, values = 0;  // values: rows × columns, column-major
  };
  std::vector<Supernode> supernodes_;
  std::vector<int> rows_;
  LargeVector<float> values_;
  std::vector<int> permutation_;  // row k of L is unknown permutation_[k]
  int widest_ = 0;                // the most rows of a supernode
  mutable Eigen::MatrixXd permuted_, gathered_;
};

// An incomplete Cholesky factor L Lᵀ ≈ A (Lin and Moré's, each column of L as long as A's, its
// diagonal scaling folded into L; lib/collection/incomplete_cholesky.cpp) in the natural pixel
// order, which on image grids preconditions far better than a fill-reducing order. L is kept in
// single precision by rows and by columns, so that both triangular solves read it sequentially:
// it only preconditions, and half the bytes is half the time of these memory-bound solves.
class IncompleteFactor {
 public:
  void compute(const SparseLower& lower);
  // The diagonal first in each column. The diagonal shift of the scaled matrix starts at
  // minimum_shift and grows fourfold on a breakdown; shift() is the one that succeeded.
  void compute(LowerColumns lower, double minimum_shift = 0.0);
  double shift() const { return shift_; }
  // x = (L Lᵀ)⁻¹ b for K interleaved channels; x may be b.
  template <int K>
  void solve(const double* b, double* x) const;

 private:
  LargeVector<int> row_start_, row_index_;  // strictly lower L by rows
  LargeVector<float> row_value_;
  LargeVector<int> column_start_, column_index_;  // strictly lower L by columns (rows of Lᵀ)
  LargeVector<float> column_value_;
  LargeVector<float> inverse_diagonal_;
  double shift_ = 0.0;
};

// The Galerkin coarse matrix Πᵀ S Π (lower triangle) of the two-level preconditioner: S a
// stencil, Π the interpolation from coarse nodes every `spacing` pixels (bilinear hat weights)
// times the matting prior's local affine model (1, guide_r, guide_g, guide_b): 4 unknowns per node, node
// (i, j) at pixel (i·spacing, j·spacing), unknown 4·(i + j·nodes_x) + m. Accumulated per pixel
// row of S Π, without forming Π.
SparseLower galerkin_coarse_matrix(const GridStencil<double>& stencil, const ImageF& guide, int spacing);

// Applies a linear operator to n·K interleaved values: out = Op(in).
using BlockOperator = std::function<void(const double* in, double* out)>;

// A coarse correction on square cells of `spacing` pixels, z += Π (ΠᵀAΠ)⁻¹ Πᵀ r per channel,
// Π per cell the matting prior's local model (1, guide) with no interpolation between cells.
// Its Galerkin matrices are dense and small (4 unknowns a cell: 560 for 640x480 at spacing
// 48), so they can hold what the two-level preconditioner's grid cannot: the pair terms'
// couplings between their two footprints, across the photo.
class CellCorrection {
 public:
  CellCorrection(const ImageF& guide, int spacing);
  int unknowns() const { return 4 * cells_x_ * cells_y_; }
  // Unknown 4·cell(pixel) + m is model term m: 1, guide_r, guide_g, guide_b.
  int cell(std::int64_t pixel) const;
  Eigen::Vector4d model(std::int64_t pixel) const;
  // Factorises ΠᵀA_cΠ, one full symmetric matrix per channel; false if one is not definite.
  bool factorize(const std::array<Eigen::MatrixXd, 3>& galerkin);
  // z += Π A_c⁻¹ Πᵀ r per channel, the three interleaved.
  void add(const double* residual, double* z) const;

 private:
  int width_, height_, spacing_, cells_x_, cells_y_;
  std::vector<float> guide_;  // 3 per pixel
  std::array<Eigen::LLT<Eigen::MatrixXd>, 3> factors_;
  mutable Eigen::MatrixXd work_;  // Πᵀr, a column per channel
};

// ΠᵀSΠ of a stencil for the cells, full.
Eigen::MatrixXd cell_galerkin_matrix(const GridStencil<double>& stencil, const CellCorrection& cells);

// The preconditioner of the iterative solver for an image's system A, on its three interleaved
// channels. It is built from a stencil Ã that approximates A: the matting Laplacian and grey
// term, and the coherence terms' and pair terms' blocks within each footprint
// (add_footprint_block), averaged over the channels; Ã leaves out the pair terms' couplings
// between their two footprints. Incomplete Cholesky S of Ã plus a coarse-grid correction,
// applied as a symmetric two-level cycle on the residuals of A itself:
//   z = ωS⁻¹r;  z += Π (ΠᵀÃΠ)⁻¹ Πᵀ(r − Az);  z += ωS⁻¹(r − Az),
// so that the second smoothing step also corrects what the pair couplings left out of Ã do
// (against residuals of Ã: 1.75x the CG iterations of the initialisation, 10 facade photos at
// 640 px with 200 k dense points; 1.4x the iterations in all on the COLMAP model). ω = 1 unless
// the largest eigenvalue of S⁻¹A is estimated above 4 even after S is refactorised with larger
// diagonal shifts (see the constructor).
// The coarse space is the matting prior's own local model: per node of a grid every `spacing`
// pixels, its bilinear hat function times 1 and times each guide channel (S ≈ aᵀI + b
// locally), which holds the error components incomplete Cholesky leaves (near-null-space of
// the matting Laplacian, anchored only by the small grey term). In the coarse factor the pair
// couplings would fill in (with them: 2.4x fewer CG iterations on 3 facade photos at 640 px,
// but a 2.5x slower setup and no faster in all), and with dense points their blocks take
// gigabytes (see PointTerms); a CellCorrection can hold them on a coarser level instead. The
// factors are kept in single precision, the vectors and sums in double (for the coarse factor
// this costs 3% more CG iterations, 2 photos at 640 px). One application at a time (work
// buffers are shared). (Factorising S separately on the two image halves, so that its
// triangular solves run on two threads, was measured and dropped: on the facade photos at
// 640 px it took 2.5x the CG iterations, 4927 against 1528 for 3 photos.)
class TwoLevelPreconditioner {
 public:
  static constexpr int kChannels = 3;
  // `system`: A, or an operator at least as large as each one the preconditioner will serve
  // (for the estimate of S⁻¹A's largest eigenvalue); used during construction only.
  TwoLevelPreconditioner(const GridStencil<double>& stencil, const ImageF& guide, int spacing,
                         const BlockOperator& system);
  // z = M⁻¹ r for the three interleaved channels; `system`: the A that CG solves; `cells`, when
  // given, its correction on cells, added to the coarse-grid one from the same residual.
  void apply(const BlockOperator& system, const double* r, double* z, const CellCorrection* cells = nullptr) const;

 private:
  template <int K>
  void coarse_correct(const double* residual, double* z) const;  // z += Π Ac⁻¹ Πᵀ residual
  double largest_smoothed_eigenvalue(const BlockOperator& system) const;  // of S⁻¹A, by power iteration

  int width_, height_, spacing_, nodes_x_, nodes_y_;
  std::vector<float> guide_;           // 3 per pixel
  IncompleteFactor smoother_;
  // ω in z = ωS⁻¹r of both smoothing steps: 1, or less where S⁻¹A reaches far above 1.
  double smoother_weight_ = 1.0;
  SinglePrecisionFactor coarse_;
  mutable std::vector<double> work_;
  mutable Eigen::MatrixXd coarse_work_;
  mutable std::vector<double> row_work_;  // the restriction's pixel rows, summed into rows of nodes
};

struct CgResult {
  long iterations = 0;             // summed over the systems
  bool converged = true;           // every system met the tolerance
  double relative_residual = 0.0;  // unless converged: the largest |b_c − A x_c| / |b_c| at the end
};

// Preconditioned conjugate gradients on K independent systems A_c x_c = b_c (one per
// interleaved channel, A and the preconditioner acting on each channel separately), run in
// lockstep so that each application serves all K; from the initial `x`, system c stops when
// |b_c − A x_c| <= tolerance·|b_c|. After max_iterations without convergence `x` holds the last
// iterate, a usable approximation that the caller reports rather than discards.
template <int K>
CgResult conjugate_gradient(const BlockOperator& multiply, const BlockOperator& preconditioner,
                            const Eigen::VectorXd& b, Eigen::VectorXd& x, double tolerance, int max_iterations);

// "conjugate gradients reached the iteration limit (2000) at relative residual 0.00031 (tolerance
// 1e-05)", for a Termination of kNoConvergence.
std::string describe_no_convergence(const CgResult& result, int max_iterations, double tolerance);

// One fixed matrix solved for several right-hand sides, with the solver the options pick for its
// size: factorised once (CHOLMOD) or preconditioned once (incomplete Cholesky, then CG).
class SpdSolver {
 public:
  SpdSolver(SparseLower lower, const LinearSolverOptions& options);
  // `x`: the initial guess for CG; receives the solution.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);
  long cg_iterations() const { return cg_iterations_; }
  // Convergence unless a CG solve stopped at its iteration limit.
  const Termination& termination() const { return termination_; }

 private:
  SparseLower lower_;
  LinearSolverOptions options_;
  CholeskyFactor direct_;
  IncompleteFactor preconditioner_;
  bool is_direct_;
  long cg_iterations_ = 0;
  Termination termination_;
};

// y = lower.selfadjointView<Lower>() * x.
void multiply_lower(const SparseLower& lower, const Eigen::VectorXd& x, Eigen::VectorXd& y);

}  // namespace intrinsic::collection::detail
