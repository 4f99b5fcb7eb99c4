#include "intrinsic/collection/linear_solver.hpp"

#include <string>

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>

#include "intrinsic/core/error.hpp"
#include "spd_solve.hpp"

namespace intrinsic::collection {

void LinearSolverOptions::validate() const {
  require(cg_tolerance > 0.0 && cg_tolerance < 1.0, "LinearSolverOptions.cg_tolerance must be in (0, 1)");
  require(cg_max_iterations >= 1, "LinearSolverOptions.cg_max_iterations must be >= 1");
}

namespace detail {

struct CholeskyFactor::Impl {
  Eigen::CholmodSupernodalLLT<SparseLower, Eigen::Lower> llt;
  bool analysed = false;
};

CholeskyFactor::CholeskyFactor() : impl_(std::make_unique<Impl>()) {}
CholeskyFactor::~CholeskyFactor() = default;

void CholeskyFactor::factorize(const SparseLower& lower) {
  if (!impl_->analysed) {
    impl_->llt.analyzePattern(lower);
    impl_->analysed = true;
  }
  impl_->llt.factorize(lower);
  if (impl_->llt.info() != Eigen::Success)
    throw Error("CHOLMOD: the system matrix is not positive definite (" + std::to_string(lower.rows()) + " unknowns)");
}

Eigen::VectorXd CholeskyFactor::solve(const Eigen::VectorXd& rhs) const { return impl_->llt.solve(rhs); }

struct IncompleteFactor::Impl {
  Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::AMDOrdering<int>> ic;
};

IncompleteFactor::IncompleteFactor() : impl_(std::make_unique<Impl>()) {}
IncompleteFactor::~IncompleteFactor() = default;

void IncompleteFactor::compute(const SparseLower& lower) {
  impl_->ic.compute(lower);
  if (impl_->ic.info() != Eigen::Success) throw Error("incomplete Cholesky failed");
}

Eigen::VectorXd IncompleteFactor::apply(const Eigen::VectorXd& residual) const { return impl_->ic.solve(residual); }

void multiply_lower(const SparseLower& lower, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.noalias() = lower.selfadjointView<Eigen::Lower>() * x;
}

int conjugate_gradient(const Multiply& multiply, const IncompleteFactor& preconditioner, const Eigen::VectorXd& b,
                       Eigen::VectorXd& x, double tolerance, int max_iterations) {
  const double b_norm = b.norm();
  if (b_norm == 0.0) {
    x.setZero();
    return 0;
  }
  Eigen::VectorXd r(b.size()), ap(b.size());
  multiply(x, ap);
  r = b - ap;
  const double threshold = tolerance * b_norm;
  if (r.norm() <= threshold) return 0;
  Eigen::VectorXd z = preconditioner.apply(r);
  Eigen::VectorXd p = z;
  double rz = r.dot(z);
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    multiply(p, ap);
    const double alpha = rz / p.dot(ap);
    x += alpha * p;
    r -= alpha * ap;
    if (r.norm() <= threshold) return iteration;
    z = preconditioner.apply(r);
    const double rz_next = r.dot(z);
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  throw Error("conjugate gradients did not reach the relative residual " + std::to_string(tolerance) + " in " +
              std::to_string(max_iterations) + " iterations (" + std::to_string(b.size()) + " unknowns)");
}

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
  cg_iterations_ += conjugate_gradient([&](const Eigen::VectorXd& in, Eigen::VectorXd& out) { multiply_lower(lower_, in, out); },
                                       preconditioner_, b, x, options_.cg_tolerance, options_.cg_max_iterations);
}

}  // namespace detail
}  // namespace intrinsic::collection
