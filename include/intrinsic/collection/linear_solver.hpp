#pragma once

#include <cstddef>

namespace intrinsic::collection {

// How the per-image sparse systems are solved. Each image's system matrix is fixed once its
// terms are known (only right-hand sides change between sweeps), so its factorisation is
// computed once and reused:
//   kCholmod            exact sparse Cholesky (CHOLMOD supernodal through Eigen), one factor
//                       per channel, kept for the sweeps;
//   kConjugateGradient  conjugate gradients preconditioned by one incomplete Cholesky factor
//                       per image (of the channel-averaged matrix), warm-started from the
//                       previous sweep; far less memory and time at photo resolutions, where
//                       an exact factor of the 5x5-stencil matting Laplacian fills in to
//                       ~50M entries (400 MB) per channel;
//   kAuto               kCholmod up to direct_max_pixels pixels, else kConjugateGradient.
enum class LinearSolverKind { kAuto, kCholmod, kConjugateGradient };

struct LinearSolverOptions {
  LinearSolverKind kind = LinearSolverKind::kAuto;
  std::size_t direct_max_pixels = 100'000;
  double cg_tolerance = 1e-6;  // on the relative residual |b − Ax| / |b|
  int cg_max_iterations = 2000;

  void validate() const;  // throws InvalidArgument naming the bad field
  bool direct(std::size_t pixels) const {
    return kind == LinearSolverKind::kCholmod || (kind == LinearSolverKind::kAuto && pixels <= direct_max_pixels);
  }
};

}  // namespace intrinsic::collection
