#pragma once

#include <functional>
#include <memory>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "intrinsic/collection/linear_solver.hpp"
#include "intrinsic/core/image.hpp"

namespace intrinsic::collection::detail {

// Symmetric positive-definite sparse matrices are stored as their lower triangle.
using SparseLower = Eigen::SparseMatrix<double>;

// An exact sparse Cholesky factor (CHOLMOD supernodal). The symbolic analysis of the first
// matrix is kept: later matrices with the same pattern are factorised numerically only.
class CholeskyFactor {
 public:
  CholeskyFactor();
  ~CholeskyFactor();
  CholeskyFactor(const CholeskyFactor&) = delete;
  CholeskyFactor& operator=(const CholeskyFactor&) = delete;

  void factorize(const SparseLower& lower);
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// An incomplete Cholesky factor (Eigen's, with Lin–Moré diagonal shifts) in the natural pixel
// order, which on image grids preconditions far better than a fill-reducing order.
class IncompleteFactor {
 public:
  IncompleteFactor();
  ~IncompleteFactor();
  IncompleteFactor(const IncompleteFactor&) = delete;
  IncompleteFactor& operator=(const IncompleteFactor&) = delete;

  void compute(const SparseLower& lower);
  Eigen::VectorXd apply(const Eigen::VectorXd& residual) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The preconditioner of the iterative solver for an image's system A: incomplete Cholesky S of
// A (the `lower` given) plus a coarse-grid correction, applied as a symmetric two-level cycle
// z = S⁻¹r;  z += P (PᵀA'P)⁻¹ Pᵀ(r − Az);  z += S⁻¹(r − Az). The coarse space is the matting
// prior's own local model: per node of a grid every `spacing` pixels, its bilinear hat function
// times 1 and times each guide channel (S ≈ aᵀI + b locally), which holds the error components
// incomplete Cholesky leaves (near-null-space of the matting Laplacian, anchored only by the
// small grey term). A' (`coarse_source`) is A without its long-range pair couplings, which would
// make the coarse matrix dense; conjugate gradients resolve those.
class TwoLevelPreconditioner {
 public:
  TwoLevelPreconditioner(SparseLower lower, const SparseLower& coarse_source, const ImageF& guide, int spacing);
  Eigen::VectorXd apply(const Eigen::VectorXd& residual) const;

 private:
  SparseLower lower_;  // A, for the residuals between the stages
  IncompleteFactor smoother_;
  Eigen::SparseMatrix<double> interpolation_;  // fine x coarse
  CholeskyFactor coarse_;
};

// y = A x.
using Multiply = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd& y)>;

// Preconditioned conjugate gradients from the initial `x` until |b − Ax| <= tolerance·|b|.
// Returns the iterations taken; throws Error when max_iterations pass without convergence.
int conjugate_gradient(const Multiply& multiply, const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& preconditioner, const Eigen::VectorXd& b,
                       Eigen::VectorXd& x, double tolerance, int max_iterations);

// One fixed matrix solved for several right-hand sides, with the solver the options pick for its
// size: factorised once (CHOLMOD) or preconditioned once (incomplete Cholesky, then CG).
class SpdSolver {
 public:
  SpdSolver(SparseLower lower, const LinearSolverOptions& options);
  // `x`: the initial guess for CG; receives the solution.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);
  long cg_iterations() const { return cg_iterations_; }

 private:
  SparseLower lower_;
  LinearSolverOptions options_;
  CholeskyFactor direct_;
  IncompleteFactor preconditioner_;
  bool is_direct_;
  long cg_iterations_ = 0;
};

// y = lower.selfadjointView<Lower>() * x.
void multiply_lower(const SparseLower& lower, const Eigen::VectorXd& x, Eigen::VectorXd& y);

}  // namespace intrinsic::collection::detail
