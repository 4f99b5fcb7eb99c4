// The Schwarz sweep of quadratic_system.hpp: preconditioned CG on each tile, where the solver
// spends its time. The tile solve is written once, always inlined, and compiled twice, for the
// baseline and for AVX2, picked at run time (intrinsic/core/lanes.hpp); its `omp simd` loops
// are vectorised for each instruction set.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "quadratic_system.hpp"

namespace intrinsic::solver::detail {
namespace {

// The four values (r0, r1, r2, s) of one pixel of an unknown, a residual or a direction.
struct Pixel {
  float r0, r1, r2, s;
};

[[gnu::always_inline]] inline Pixel operator+(Pixel a, Pixel b) {
  return {a.r0 + b.r0, a.r1 + b.r1, a.r2 + b.r2, a.s + b.s};
}
[[gnu::always_inline]] inline Pixel operator-(Pixel a, Pixel b) {
  return {a.r0 - b.r0, a.r1 - b.r1, a.r2 - b.r2, a.s - b.s};
}
[[gnu::always_inline]] inline Pixel operator*(float k, Pixel a) { return {k * a.r0, k * a.r1, k * a.r2, k * a.s}; }
[[gnu::always_inline]] inline float dot(Pixel a, Pixel b) {
  return a.r0 * b.r0 + a.r1 * b.r1 + a.r2 * b.r2 + a.s * b.s;
}

// The four planes of a vector, one per unknown.
using Planes = std::array<float*, 4>;
using ConstPlanes = std::array<const float*, 4>;

template <typename P>
[[gnu::always_inline]] inline Pixel load(const P& planes, std::ptrdiff_t i) {
  return {planes[0][i], planes[1][i], planes[2][i], planes[3][i]};
}
[[gnu::always_inline]] inline void store(const Planes& planes, std::ptrdiff_t i, Pixel v) {
  planes[0][i] = v.r0;
  planes[1][i] = v.r1;
  planes[2][i] = v.r2;
  planes[3][i] = v.s;
}

// The system's coefficient planes, indexed by its padded pixel index g (row stride `stride`).
struct Coefficients {
  const float *alpha, *beta, *m, *gamma;
  const float *ar_right, *ar_down, *as_right, *as_down;
  const float *pre_perp, *pre_gamma, *pre_m, *pre_alpha;
  std::ptrdiff_t stride;

  [[gnu::always_inline]] explicit Coefficients(const QuadraticSystem& sys)
      : alpha(sys.alpha.data()), beta(sys.beta.data()), m(sys.m.data()), gamma(sys.gamma.data()),
        ar_right(sys.ar_right.data()), ar_down(sys.ar_down.data()), as_right(sys.as_right.data()),
        as_down(sys.as_down.data()), pre_perp(sys.pre_perp.data()), pre_gamma(sys.pre_gamma.data()),
        pre_m(sys.pre_m.data()), pre_alpha(sys.pre_alpha.data()),
        stride(static_cast<std::ptrdiff_t>(sys.grid.stride())) {}
};

// The weights of a pixel's four edges, from planes of right and down couplings.
struct Edges {
  float right, left, down, up;
};

[[gnu::always_inline]] inline Edges edges_at(const float* right, const float* down, std::ptrdiff_t g,
                                             std::ptrdiff_t stride) {
  return {right[g], right[g - 1], down[g], down[g - stride]};
}

// `diagonal` less the couplings of one plane's pixel l to its neighbours (row stride `stride`).
[[gnu::always_inline]] inline float minus_neighbours(float diagonal, Edges e, const float* plane,
                                                     std::ptrdiff_t l, std::ptrdiff_t stride) {
  return diagonal - e.right * plane[l + 1] - e.left * plane[l - 1] - e.down * plane[l + stride] -
         e.up * plane[l - stride];
}

// (A v) at pixel g of the system, v's pixel at index l of planes of row stride `stride` (the
// system's own grid or a tile's): the diagonal block less the edge couplings.
template <typename P>
[[gnu::always_inline]] inline Pixel apply_system(const Coefficients& a, std::ptrdiff_t g, const P& v, std::ptrdiff_t l,
                                                 std::ptrdiff_t stride) {
  const Pixel c = load(v, l);
  const float mean = (c.r0 + c.r1 + c.r2) * (1.0f / 3.0f);
  const float alpha = a.alpha[g], beta = a.beta[g], m = a.m[g];
  const Edges er = edges_at(a.ar_right, a.ar_down, g, a.stride), es = edges_at(a.as_right, a.as_down, g, a.stride);
  return {minus_neighbours(alpha * c.r0 + beta * (c.r0 - mean) + m * c.s, er, v[0], l, stride),
          minus_neighbours(alpha * c.r1 + beta * (c.r1 - mean) + m * c.s, er, v[1], l, stride),
          minus_neighbours(alpha * c.r2 + beta * (c.r2 - mean) + m * c.s, er, v[2], l, stride),
          minus_neighbours(3.0f * m * mean + a.gamma[g] * c.s, es, v[3], l, stride)};
}

// M^-1 e with M pixel g's diagonal block, inverted in the basis of QuadraticSystem's pre_* planes.
[[gnu::always_inline]] inline Pixel precondition(const Coefficients& a, std::ptrdiff_t g, Pixel e) {
  const float mean = (e.r0 + e.r1 + e.r2) * (1.0f / 3.0f);
  const float mean_z = a.pre_gamma[g] * mean - a.pre_m[g] * e.s;
  return {(e.r0 - mean) * a.pre_perp[g] + mean_z, (e.r1 - mean) * a.pre_perp[g] + mean_z,
          (e.r2 - mean) * a.pre_perp[g] + mean_z, a.pre_alpha[g] * e.s - 3.0f * a.pre_m[g] * mean};
}

// A tile of the system's grid, `width` x `height` pixels from `origin` (its first pixel's
// index in the system's padded grid), and its own grid padded by one pixel, whose zero border
// stands for the fixed neighbouring tiles in the tile's search directions.
struct Tile {
  int width, height;
  std::ptrdiff_t origin, system_stride;
  std::ptrdiff_t stride;  // of the tile's padded grid

  [[gnu::always_inline]] Tile(const PaddedGrid& grid, int x0, int y0, int x1, int y1)
      : width(x1 - x0), height(y1 - y0), origin(static_cast<std::ptrdiff_t>(grid.index(x0, y0))),
        system_stride(static_cast<std::ptrdiff_t>(grid.stride())), stride(x1 - x0 + 2) {}

  [[gnu::always_inline]] std::size_t padded_size() const { return static_cast<std::size_t>(stride) * (height + 2); }
  // Row ly's first pixel in the system's grid and in the tile's.
  [[gnu::always_inline]] std::ptrdiff_t system_row(int ly) const { return origin + ly * system_stride; }
  [[gnu::always_inline]] std::ptrdiff_t row(int ly) const { return (ly + 1) * stride + 1; }
};

// CG's vectors on a tile's padded grid.
struct TileVectors {
  Planes residual, z, p, q, delta;
};

// Per-thread storage of TileVectors, reused from tile to tile.
struct TileBuffers {
  static constexpr std::size_t kPlanes = 5 * 4;  // TileVectors' planes
  std::vector<float> storage;

  // The vectors for `tile`, p and delta zero (so are their borders, which stay so).
  [[gnu::always_inline]] TileVectors prepare(const Tile& tile) {
    const std::size_t size = tile.padded_size();
    if (storage.size() < size * kPlanes) storage.resize(size * kPlanes);
    TileVectors v;
    float* next = storage.data();
    for (Planes* planes : {&v.residual, &v.z, &v.p, &v.q, &v.delta})
      for (float*& plane : *planes) plane = next, next += size;
    for (float* plane : v.p) std::fill_n(plane, size, 0.0f);
    for (float* plane : v.delta) std::fill_n(plane, size, 0.0f);
    return v;
  }
};

// The sum over the tile's pixels of kernel(g, l), g a pixel's index in the system's grid and l
// in the tile's. Each row sums in float (vectorised by `omp simd`), the rows in double. The
// kernel is a function, not the loop's body, because GCC turns the body's struct locals into
// per-lane arrays, which the vectoriser cannot handle; inlined after that, they become registers.
template <typename Kernel>
[[gnu::always_inline]] inline double sum_over_tile(const Tile& tile, const Kernel& kernel) {
  double sum = 0.0;
  for (int ly = 0; ly < tile.height; ++ly) {
    const std::ptrdiff_t base = tile.system_row(ly), local = tile.row(ly);
    float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
    for (int lx = 0; lx < tile.width; ++lx) row_sum += kernel(base + lx, local + lx);
    sum += row_sum;
  }
  return sum;
}

// The residual b - A x of the full system over the tile (the neighbouring tiles' values enter
// here and stay fixed), and p = M^-1 of it, the first search direction; returns residual . p.
[[gnu::always_inline]] inline double start(const Coefficients& a, const QuadraticSystem& sys, const PaddedLayers& x,
                                           const Tile& tile, const TileVectors& v) {
  const ConstPlanes xs = {x.planes[0].data(), x.planes[1].data(), x.planes[2].data(), x.planes[3].data()};
  const ConstPlanes rhs = {sys.rhs[0].data(), sys.rhs[1].data(), sys.rhs[2].data(), sys.rhs[3].data()};
  return sum_over_tile(tile, [&](std::ptrdiff_t g, std::ptrdiff_t l) __attribute__((always_inline)) {
    const Pixel e = load(rhs, g) - apply_system(a, g, xs, g, a.stride);
    const Pixel n = precondition(a, g, e);
    store(v.residual, l, e);
    store(v.p, l, n);
    return dot(e, n);
  });
}

// q = A_tile p, the tile's own block of A (couplings across the tile's border meet p's zero
// border); returns p . q.
[[gnu::always_inline]] inline double apply_to_direction(const Coefficients& a, const Tile& tile, const TileVectors& v) {
  return sum_over_tile(tile, [&](std::ptrdiff_t g, std::ptrdiff_t l) __attribute__((always_inline)) {
    const Pixel u = apply_system(a, g, v.p, l, tile.stride);
    store(v.q, l, u);
    return dot(load(v.p, l), u);
  });
}

// The step of length `step` along p: delta += step p, residual -= step q, and z = M^-1 residual;
// returns residual . z.
[[gnu::always_inline]] inline double take_step(const Coefficients& a, const Tile& tile, float step,
                                               const TileVectors& v) {
  return sum_over_tile(tile, [&](std::ptrdiff_t g, std::ptrdiff_t l) __attribute__((always_inline)) {
    store(v.delta, l, load(v.delta, l) + step * load(v.p, l));
    const Pixel e = load(v.residual, l) - step * load(v.q, l);
    store(v.residual, l, e);
    const Pixel n = precondition(a, g, e);
    store(v.z, l, n);
    return dot(e, n);
  });
}

// The next search direction, p = z + beta p.
[[gnu::always_inline]] inline void next_direction(const Tile& tile, float beta, const TileVectors& v) {
  for (int ly = 0; ly < tile.height; ++ly)
    for (int c = 0; c < 4; ++c) {
      float* __restrict p = v.p[c] + tile.row(ly);
      const float* __restrict z = v.z[c] + tile.row(ly);
#pragma omp simd
      for (int lx = 0; lx < tile.width; ++lx) p[lx] = z[lx] + beta * p[lx];
    }
}

// x += delta over the tile.
[[gnu::always_inline]] inline void add_correction(const Tile& tile, const TileVectors& v, PaddedLayers& x) {
  for (int ly = 0; ly < tile.height; ++ly)
    for (int c = 0; c < 4; ++c) {
      float* __restrict xc = x.planes[c].data() + tile.system_row(ly);
      const float* __restrict delta = v.delta[c] + tile.row(ly);
#pragma omp simd
      for (int lx = 0; lx < tile.width; ++lx) xc[lx] += delta[lx];
    }
}

// `iterations` steps of block-Jacobi preconditioned CG on the tile's unknowns, the rest of x
// held fixed, then x += the tile's correction.
[[gnu::always_inline]] inline void solve_tile(const QuadraticSystem& sys, PaddedLayers& x, const Tile& tile,
                                              int iterations, TileBuffers& buffers) {
  const Coefficients a(sys);
  const TileVectors v = buffers.prepare(tile);
  double rz = start(a, sys, x, tile, v);
  const double rz0 = rz;
  for (int it = 0; it < iterations && rz > 1e-30 && rz > 1e-14 * rz0; ++it) {
    const double pq = apply_to_direction(a, tile, v);
    if (!(pq > 0.0)) break;
    const double rz_next = take_step(a, tile, static_cast<float>(rz / pq), v);
    next_direction(tile, static_cast<float>(rz_next / rz), v);
    rz = rz_next;
  }
  add_correction(tile, v, x);
}

void solve_tile_baseline(const QuadraticSystem& sys, PaddedLayers& x, const Tile& tile, int iterations,
                         TileBuffers& buffers) {
  solve_tile(sys, x, tile, iterations, buffers);
}
INTRINSIC_TARGET_AVX2 void solve_tile_avx2(const QuadraticSystem& sys, PaddedLayers& x, const Tile& tile,
                                           int iterations, TileBuffers& buffers) {
  solve_tile(sys, x, tile, iterations, buffers);
}

}  // namespace

void schwarz_sweep(const QuadraticSystem& sys, PaddedLayers& x, int tile_size, int pcg_iterations, int offset) {
  const auto solve = intrinsic::detail::use_avx2() ? &solve_tile_avx2 : &solve_tile_baseline;
  // The tile grid starts at -offset, so the first row and column of tiles may be partial.
  offset %= tile_size;
  const int w = sys.grid.width, h = sys.grid.height;
  const int tiles_x = (w + offset + tile_size - 1) / tile_size;
  const int tiles_y = (h + offset + tile_size - 1) / tile_size;
  for (int colour = 0; colour < 2; ++colour) {
    // Tiles of one colour share no edge, so they can be solved at the same time.
    parallel_for(tiles_x * tiles_y, [&](std::int64_t first, std::int64_t last) {
      thread_local TileBuffers buffers;
      for (std::int64_t i = first; i < last; ++i) {
        const int tx = static_cast<int>(i % tiles_x), ty = static_cast<int>(i / tiles_x);
        if ((tx + ty) % 2 != colour) continue;
        const int x0 = std::max(0, tx * tile_size - offset), y0 = std::max(0, ty * tile_size - offset);
        const int x1 = std::min((tx + 1) * tile_size - offset, w);
        const int y1 = std::min((ty + 1) * tile_size - offset, h);
        if (x1 > x0 && y1 > y0) solve(sys, x, Tile(sys.grid, x0, y0, x1, y1), pcg_iterations, buffers);
      }
    }, 1);
  }
}

}  // namespace intrinsic::solver::detail
