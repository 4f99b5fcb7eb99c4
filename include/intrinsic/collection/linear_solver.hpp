#pragma once

#include <cstddef>
#include <string_view>

namespace intrinsic::collection {

// How the per-image sparse systems are solved. Each image's system matrix is fixed once its
// terms are known (only right-hand sides change between sweeps), so its factorisation is
// computed once and reused:
//   kCholmod            exact sparse Cholesky (CHOLMOD supernodal through Eigen), one factor
//                       per channel, kept for the sweeps;
//   kConjugateGradient  conjugate gradients with one preconditioner per image, built once
//                       from the channel-averaged matrix: incomplete Cholesky plus a coarse-grid
//                       correction in the matting prior's local affine model (a direct factor
//                       every coarse_spacing pixels); warm-started from the previous sweep. At photo
//                       resolutions an exact factor fills in too much to keep three per photo
//                       (docs/design-notes.md);
//   kAuto               kCholmod up to direct_max_pixels pixels, else kConjugateGradient.
enum class LinearSolverKind { kAuto, kCholmod, kConjugateGradient };

// The kind named "auto", "cholmod" or "cg" (as intrinsic-collection's --solver); InvalidArgument
// for any other name.
LinearSolverKind parse_linear_solver_kind(std::string_view name);

struct LinearSolverOptions {
  LinearSolverKind kind = LinearSolverKind::kAuto;
  std::size_t direct_max_pixels = 50'000;
  // Bound on the bytes of the direct solver's sparse factors held at once over all photos
  // (three per photo, kept for the sweeps), 0 for none. They are what grows faster than the
  // pixels: at 640 px one photo's can take gigabytes. A factorisation that would pass it throws
  // Error naming the photo before the factor is allocated.
  std::size_t max_factor_bytes = 0;
  // On the relative residual |b − Ax| / |b|, for a solve whose result is final (lighting
  // transfer; the illumination's initialisation when no sweeps follow it).
  double cg_tolerance = 1e-5;
  // The same for the block Gauss–Seidel's sweeps (each warm-started from the previous one): each
  // is one step of an outer iteration whose own change is far larger (docs/design-notes.md).
  double sweep_cg_tolerance = 1e-3;
  // The same for the initialisation when sweeps follow it: sweep 1 adds the coherence term and
  // moves every photo far from it, so precision here is mostly undone (docs/design-notes.md).
  double init_cg_tolerance = 1e-2;
  int cg_max_iterations = 2000;
  // Pixels between the coarse-grid nodes of the CG preconditioner: a wider grid costs a few more
  // iterations and makes each cheaper (docs/design-notes.md).
  int coarse_spacing = 12;
  // The initialisation's preconditioner adds a correction on cells of cell_spacing pixels that
  // holds the pair terms' couplings between their two footprints, which its grid leaves out, in
  // photos with at least cell_min_pairs_per_pixel pair terms per pixel (0 spacing: never). It
  // costs its setup and a few percent of each CG iteration (docs/design-notes.md).
  int cell_spacing = 48;
  double cell_min_pairs_per_pixel = 0.1;

  void validate() const;  // throws InvalidArgument naming the bad field
  bool direct(std::size_t pixels) const {
    return kind == LinearSolverKind::kCholmod || (kind == LinearSolverKind::kAuto && pixels <= direct_max_pixels);
  }
};

}  // namespace intrinsic::collection
