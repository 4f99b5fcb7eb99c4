#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "intrinsic/solver/intrinsic_energy.hpp"
#include "intrinsic/solver/log_layers.hpp"

namespace intrinsic::solver::detail {

// A width x height pixel grid stored with a border of one zero pixel on every side, so that
// 4-neighbour stencils need no bounds checks: pixel (x, y) is at (y + 1) * stride + x + 1.
struct PaddedGrid {
  int width = 0;
  int height = 0;

  std::size_t stride() const { return static_cast<std::size_t>(width) + 2; }
  std::size_t size() const { return stride() * (static_cast<std::size_t>(height) + 2); }
  std::size_t index(int x, int y) const { return (static_cast<std::size_t>(y) + 1) * stride() + x + 1; }
};

// The unknowns (r0, r1, r2, s) on a padded grid; the border stays zero.
struct PaddedLayers {
  PaddedGrid grid;
  std::array<std::vector<float>, 4> planes;

  void load(const LogLayers& layers);
  void store(LogLayers& layers) const;
};

// The IRLS surrogate of the energy at one level with the auxiliaries held fixed: a sparse
// symmetric system A x = b over x = (r0, r1, r2, s) per pixel. Per pixel the diagonal block is
//   [ alpha I + beta P    m 1 ]
//   [ m 1^T               gamma ]      with P = I - 1 1^T / 3 (the chroma projector),
// and each 4-neighbour edge couples r channels by -ar and s by -as. Stored as padded planes
// (every coefficient is zero on the border), with the block's inverse for preconditioning.
struct QuadraticSystem {
  PaddedGrid grid;
  std::vector<float> alpha, beta, m, gamma;
  std::vector<float> ar_right, ar_down, as_right, as_down;
  // The block inverse in the basis (mean of r, s) x (chroma of r): the chroma part has
  // eigenvalue alpha + beta; the 2x2 part [alpha, m; 3m, gamma] is inverted as
  // [pre_gamma, -pre_m; -3 pre_m, pre_alpha].
  std::vector<float> pre_perp, pre_gamma, pre_m, pre_alpha;
  std::array<std::vector<float>, 4> rhs;

  void resize(int width, int height);
};

// Fills `system` from the energy: IRLS weights of eq. 6 at `current`, auxiliaries `aux`.
void assemble(const IntrinsicEnergy& energy, const LogLayers& current,
              const IntrinsicEnergy::Auxiliaries& aux, QuadraticSystem& system);

// One multiplicative Schwarz sweep over square tiles of side `tile_size`, coloured like a
// checkerboard: all tiles of one colour are solved in parallel, each by `pcg_iterations` steps
// of block-Jacobi preconditioned CG on its own unknowns with the neighbouring tiles' values
// fixed, then the other colour. Every step lowers the quadratic, so the sweep does too. The tile
// grid is shifted by `offset` pixels (callers alternate it so that tile seams move). In
// schwarz_sweep.cpp, on AVX2 where intrinsic::detail::use_avx2() says so, else on the baseline;
// the two differ only by the rounding of the CG's dot products (lanes summed in another order).
void schwarz_sweep(const QuadraticSystem& system, PaddedLayers& x, int tile_size, int pcg_iterations,
                   int offset = 0);

// A coarse correction for the flip-flop (section 6.2), whose auxiliaries, held fixed while
// w_u = 1000 pins a stroke's pixels to them, let a stroke as a whole move only slowly. For each
// constant-shading or constant-reflectance stroke, the exact minimiser of the surrogate `system`
// over the four directions that shift r0, r1, r2 or s uniformly on the stroke's pixels, with the
// stroke's auxiliary following the components it constrains (so the stroke's own term is
// unchanged). Recolour strokes have fixed targets and are not moved.
void correct_strokes(const QuadraticSystem& system, const IntrinsicEnergy& energy,
                     const IntrinsicEnergy::Auxiliaries& aux, PaddedLayers& x);

// 0.5 x^T A x - b^T x, for tests of the sweep.
double quadratic_value(const QuadraticSystem& system, const PaddedLayers& x);

}  // namespace intrinsic::solver::detail
