#include "intrinsic/collection/linear_solver.hpp"

#include <string>
#include <utility>

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>

#include "intrinsic/core/error.hpp"
#include "spd_solve.hpp"

namespace intrinsic::collection {

void LinearSolverOptions::validate() const {
  require(cg_tolerance > 0.0 && cg_tolerance < 1.0, "LinearSolverOptions.cg_tolerance must be in (0, 1)");
  require(cg_max_iterations >= 1, "LinearSolverOptions.cg_max_iterations must be >= 1");
  require(coarse_spacing >= 2, "LinearSolverOptions.coarse_spacing must be >= 2");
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
    // AMD alone: CHOLMOD's default also tries METIS, whose set-up dominates on the small and
    // mid-sized systems solved directly here.
    impl_->llt.cholmod().nmethods = 1;
    impl_->llt.cholmod().method[0].ordering = CHOLMOD_AMD;
    impl_->llt.cholmod().postorder = 1;
    impl_->llt.analyzePattern(lower);
    impl_->analysed = true;
  }
  impl_->llt.factorize(lower);
  if (impl_->llt.info() != Eigen::Success)
    throw Error("CHOLMOD: the system matrix is not positive definite (" + std::to_string(lower.rows()) + " unknowns)");
}

Eigen::VectorXd CholeskyFactor::solve(const Eigen::VectorXd& rhs) const { return impl_->llt.solve(rhs); }

struct IncompleteFactor::Impl {
  Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>> ic;
};

IncompleteFactor::IncompleteFactor() : impl_(std::make_unique<Impl>()) {}
IncompleteFactor::~IncompleteFactor() = default;

void IncompleteFactor::compute(const SparseLower& lower) {
  impl_->ic.compute(lower);
  if (impl_->ic.info() != Eigen::Success) throw Error("incomplete Cholesky failed");
}

Eigen::VectorXd IncompleteFactor::apply(const Eigen::VectorXd& residual) const { return impl_->ic.solve(residual); }

TwoLevelPreconditioner::TwoLevelPreconditioner(SparseLower lower, const SparseLower& coarse_source, const ImageF& guide,
                                               int spacing)
    : lower_(std::move(lower)) {
  smoother_.compute(lower_);
  const int width = guide.width(), height = guide.height();
  const int nodes_x = (width - 1 + spacing - 1) / spacing + 1;
  const int nodes_y = (height - 1 + spacing - 1) / spacing + 1;
  // Per node: the hat function, and the hat times each guide channel.
  std::vector<Eigen::Triplet<double>> weights;
  weights.reserve(static_cast<std::size_t>(width) * height * 16);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int i = x / spacing, j = y / spacing;
      const double fx = static_cast<double>(x - i * spacing) / spacing, fy = static_cast<double>(y - j * spacing) / spacing;
      const int row = x + y * width;
      const float* colour = guide.pixel(x, y);
      const auto add = [&](int ni, int nj, double w) {
        if (w <= 0.0) return;
        const int node = std::min(ni, nodes_x - 1) + std::min(nj, nodes_y - 1) * nodes_x;
        weights.emplace_back(row, 4 * node, w);
        for (int c = 0; c < 3; ++c) weights.emplace_back(row, 4 * node + 1 + c, w * colour[c]);
      };
      add(i, j, (1 - fx) * (1 - fy));
      add(i + 1, j, fx * (1 - fy));
      add(i, j + 1, (1 - fx) * fy);
      add(i + 1, j + 1, fx * fy);
    }
  interpolation_.resize(static_cast<Eigen::Index>(width) * height, 4 * static_cast<Eigen::Index>(nodes_x) * nodes_y);
  interpolation_.setFromTriplets(weights.begin(), weights.end());
  const Eigen::SparseMatrix<double> full = coarse_source.selfadjointView<Eigen::Lower>();
  const Eigen::SparseMatrix<double> product = full * interpolation_;
  Eigen::SparseMatrix<double> coarse = interpolation_.transpose() * product;
  // A node whose pixels are all black has dependent columns; a tiny ridge keeps the coarse
  // matrix definite without changing the correction elsewhere.
  const double ridge = 1e-9 * coarse.diagonal().cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < coarse.rows(); ++i) coarse.coeffRef(i, i) += ridge;
  coarse_.factorize(coarse.triangularView<Eigen::Lower>());
}

Eigen::VectorXd TwoLevelPreconditioner::apply(const Eigen::VectorXd& residual) const {
  // Smooth, correct the remaining residual on the coarse grid, smooth again: each stage acts on
  // what the previous one left, where the additive form sums independent corrections (on the
  // facade photos at 320 px this cuts CG iterations ~5x for ~2x the cost of one application).
  Eigen::VectorXd z = smoother_.apply(residual);
  Eigen::VectorXd r = residual;
  r.noalias() -= lower_.selfadjointView<Eigen::Lower>() * z;
  z.noalias() += interpolation_ * coarse_.solve(interpolation_.transpose() * r);
  r = residual;
  r.noalias() -= lower_.selfadjointView<Eigen::Lower>() * z;
  z += smoother_.apply(r);
  return z;
}

void multiply_lower(const SparseLower& lower, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.noalias() = lower.selfadjointView<Eigen::Lower>() * x;
}

int conjugate_gradient(const Multiply& multiply, const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& preconditioner, const Eigen::VectorXd& b,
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
  Eigen::VectorXd z = preconditioner(r);
  Eigen::VectorXd p = z;
  double rz = r.dot(z);
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    multiply(p, ap);
    const double alpha = rz / p.dot(ap);
    x += alpha * p;
    r -= alpha * ap;
    if (r.norm() <= threshold) return iteration;
    z = preconditioner(r);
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
                                       [&](const Eigen::VectorXd& r) { return preconditioner_.apply(r); }, b, x,
                                       options_.cg_tolerance, options_.cg_max_iterations);
}

}  // namespace detail
}  // namespace intrinsic::collection
