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
//                       resolutions an exact factor fills in: the 5x5-stencil matting Laplacian
//                       alone gives ~50M entries (~400 MB, ~3·10^10 flops) at 640x480, and the
//                       long-range pair couplings add more, too much to keep three per photo
//                       (bench/RESULTS.md: at 320x240 CHOLMOD took 2.65x the time and 9x the
//                       memory of this solver for the same 10 photos);
//   kAuto               kCholmod up to direct_max_pixels pixels, else kConjugateGradient.
enum class LinearSolverKind { kAuto, kCholmod, kConjugateGradient };

// The kind named "auto", "cholmod" or "cg" (as intrinsic-collection's --solver); InvalidArgument
// for any other name.
LinearSolverKind parse_linear_solver_kind(std::string_view name);

struct LinearSolverOptions {
  LinearSolverKind kind = LinearSolverKind::kAuto;
  std::size_t direct_max_pixels = 50'000;
  // On the relative residual |b − Ax| / |b|, for a solve whose result is final (lighting
  // transfer; the illumination's initialisation when no sweeps follow it).
  double cg_tolerance = 1e-5;
  // The same for the block Gauss–Seidel's sweeps (each warm-started from the previous one): each
  // is one step of an outer iteration whose own change is far larger. Facade, 10 photos at
  // 640 px, against 1e-5 for the initialisation and 1e-4 for the sweeps: LMSE unchanged, spread
  // 0.0721 → 0.0722, final energy 2·10⁻⁴ higher relative, for 44% fewer CG iterations
  // (bench/RESULTS.md).
  double sweep_cg_tolerance = 1e-3;
  // The same for the initialisation when sweeps follow it. Sweep 1 adds the coherence term and
  // moves every photo far from it (the energy falls 10x), so precision here is mostly undone:
  // facade, 10 photos at 640 px, against 1e-3, the final energy's distance to that of exact
  // solves grows from 1.86·10⁻³ to 1.91·10⁻³ (relative) with 161 k dense points and 17% fewer
  // CG iterations; on the COLMAP model from 1.8·10⁻⁴ to 2.1·10⁻⁴ (bench/RESULTS.md).
  double init_cg_tolerance = 1e-2;
  int cg_max_iterations = 2000;
  // Pixels between the coarse-grid nodes of the CG preconditioner. A wider grid costs a few more
  // iterations and makes each far cheaper: its factor's solve was 12% of a run at 8. Facade, 10
  // photos at 640 px: COLMAP model 8 → 1253 CG iterations in 25.8 s, 12 → 1359 in 21.2 s, 16 →
  // 1457 in 21.1 s; 161 k dense points 8 → 58.6 s, 12 → 52.5 s, where the iterations hardly
  // change (the pair couplings, which no grid holds, set them). (Earlier, one channel per CG as
  // of commit 8cf2078, 2 photos: 16 → 2113 iterations, 8 → 1533, 6 → 1350 for the same time.)
  int coarse_spacing = 12;
  // The initialisation's preconditioner adds a correction on cells of cell_spacing pixels that
  // holds the pair terms' couplings between their two footprints, which its grid leaves out, in
  // photos with at least cell_min_pairs_per_pixel pair terms per pixel (0 spacing: never). It
  // costs its setup and a few percent of each CG iteration. Facade, 10 photos at 640 px: 200 k
  // dense points (0.38 pair terms a pixel) 2346 -> 1674 CG iterations, end to end 52.5 -> 48.2 s;
  // 161 k (0.36 a pixel) 42.6 -> 39.6 s; 70 k (0.44) 30.2 -> 28.7 s; 0.26 a pixel 23.3 -> 23.2 s;
  // the COLMAP model (0.012 a pixel) no fewer iterations, 16.9 -> 19.1 s (bench/RESULTS.md).
  int cell_spacing = 48;
  double cell_min_pairs_per_pixel = 0.1;

  void validate() const;  // throws InvalidArgument naming the bad field
  bool direct(std::size_t pixels) const {
    return kind == LinearSolverKind::kCholmod || (kind == LinearSolverKind::kAuto && pixels <= direct_max_pixels);
  }
};

}  // namespace intrinsic::collection
