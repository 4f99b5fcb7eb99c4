#include "quadratic_system.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "fast_math.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::solver::detail {

void QuadraticSystem::resize(int w, int h) {
  width = w;
  height = h;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  for (auto* plane : {&alpha, &beta, &m, &gamma, &ar_right, &ar_down, &as_right, &as_down}) plane->resize(n);
  for (auto& plane : rhs) plane.resize(n);
}

void assemble(const IntrinsicEnergy& energy, const LogLayers& current,
              const IntrinsicEnergy::Auxiliaries& aux, QuadraticSystem& sys) {
  const IntrinsicOptions& o = energy.options();
  const int w = energy.width(), h = energy.height();
  sys.resize(w, h);
  const float sparsity = o.w_reg * o.w_sparsity;
  const float smooth = o.w_reg * o.w_shading;
  const float global = o.w_reg * o.w_global;
  const float chroma = o.w_reg * o.w_chroma;
  const float delta2 = o.delta * o.delta;
  const auto& r = current.r;
  const auto& li = energy.log_image();

  // Edge couplings first: the diagonal needs all four edges of a pixel.
  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (std::int64_t y = y0; y < y1; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * w;
      const float* __restrict r0 = r[0].data() + row;
      const float* __restrict r1 = r[1].data() + row;
      const float* __restrict r2 = r[2].data() + row;
      const float* __restrict chroma_right = energy.chroma_weight_right().data() + row;
      const float* __restrict chroma_down = energy.chroma_weight_down().data() + row;
      const float* __restrict shading_right = energy.shading_weight_right().data() + row;
      const float* __restrict shading_down = energy.shading_weight_down().data() + row;
      float* __restrict ar_right = sys.ar_right.data() + row;
      float* __restrict ar_down = sys.ar_down.data() + row;
      float* __restrict as_right = sys.as_right.data() + row;
      float* __restrict as_down = sys.as_down.data() + row;
      // Edge weights are 0 where an edge leaves the grid; the last row's down edges and the
      // last column's right edge read their own pixel instead, harmlessly.
      const std::size_t down = y + 1 < h ? static_cast<std::size_t>(w) : 0;
      const int last = w - 1;
#pragma omp simd
      for (int x = 0; x < last; ++x) {
        const float a0 = r0[x] - r0[x + 1], a1 = r1[x] - r1[x + 1], a2 = r2[x] - r2[x + 1];
        ar_right[x] = sparsity * chroma_right[x] * irls_weight(a0 * a0 + a1 * a1 + a2 * a2, o.p, delta2);
      }
      ar_right[last] = 0.0f;
#pragma omp simd
      for (int x = 0; x < w; ++x) {
        const float b0 = r0[x] - r0[x + down], b1 = r1[x] - r1[x + down], b2 = r2[x] - r2[x + down];
        ar_down[x] = sparsity * chroma_down[x] * irls_weight(b0 * b0 + b1 * b1 + b2 * b2, o.p, delta2);
        as_right[x] = smooth * shading_right[x];
        as_down[x] = smooth * shading_down[x];
      }
    }
  });

  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (std::int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * w + x;
        auto irls = [&](std::size_t j, float omega) {
          float d2 = 0.0f;
          for (int c = 0; c < 3; ++c) d2 += (r[c][k] - r[c][j]) * (r[c][k] - r[c][j]);
          return sparsity * omega * irls_weight(d2, o.p, delta2);
        };
        sys.ar_right[k] = x + 1 < w ? irls(k + 1, energy.chroma_weight_right()[k]) : 0.0f;
        sys.ar_down[k] = y + 1 < h ? irls(k + w, energy.chroma_weight_down()[k]) : 0.0f;
        sys.as_right[k] = smooth * energy.shading_weight_right()[k];
        sys.as_down[k] = smooth * energy.shading_weight_down()[k];
      }
  });

  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (std::int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * w + x;
        const float m = energy.fit_weight()[k];
        float ar = sys.ar_right[k] + sys.ar_down[k];
        float as = sys.as_right[k] + sys.as_down[k];
        if (x > 0) ar += sys.ar_right[k - 1], as += sys.as_right[k - 1];
        if (y > 0) ar += sys.ar_down[k - w], as += sys.as_down[k - w];

        float alpha = m + ar;
        float gamma = 3.0f * m + as;
        const float beta = chroma * m;
        const float mean_i = (li[0][k] + li[1][k] + li[2][k]) * (1.0f / 3.0f);
        float b[4];
        for (int c = 0; c < 3; ++c) b[c] = m * li[c][k] + beta * (li[c][k] - mean_i);
        b[3] = m * (li[0][k] + li[1][k] + li[2][k]);

        if (const std::int32_t bin = energy.chroma_bin()[k]; bin >= 0) {
          const float g = global * m;
          alpha += g;
          for (int c = 0; c < 3; ++c) b[c] += g * aux.bin[bin][c];
        }
        if (const std::uint8_t id = energy.stroke_id()[k]; id > 0) {
          const float u = o.w_user * energy.stroke_weight()[k];
          const Eigen::Vector4f& a = aux.stroke[id - 1];
          if (energy.strokes()[id - 1].type == io::StrokeType::kConstantShading) {
            gamma += u;
            b[3] += u * a[3];
          } else {
            alpha += u;
            for (int c = 0; c < 3; ++c) b[c] += u * a[c];
          }
        }
        if (energy.has_model()) {
          const float stab = o.w_stab * energy.model_confidence()[k];
          alpha += stab;
          for (int c = 0; c < 3; ++c) b[c] += stab * energy.model()[c][k];
        }
        sys.alpha[k] = alpha;
        sys.beta[k] = beta;
        sys.m[k] = m;
        sys.gamma[k] = gamma;
        for (int c = 0; c < 4; ++c) sys.rhs[c][k] = b[c];
      }
  });
}

namespace {

// Per-thread buffers of one tile's sub-problem, on a grid padded by one pixel of zeros so that
// the neighbour stencil needs no bounds checks. One allocation, reused across tiles and calls.
struct TileBuffers {
  enum Plane {
    kDiag, kBeta, kM, kGamma,                  // block coefficients
    kArRight, kArDown, kAsRight, kAsDown,      // couplings inside the tile only
    kPrePerp, kPreGamma, kPreM, kPreAlpha,     // block-Jacobi inverse
    kRes0, kZ0 = kRes0 + 4, kP0 = kZ0 + 4, kQ0 = kP0 + 4, kDelta0 = kQ0 + 4,
    kPlaneCount = kDelta0 + 4
  };
  std::vector<float> storage;
  std::size_t stride = 0;

  void resize(std::size_t n) {
    stride = n;
    if (storage.size() < n * kPlaneCount) storage.resize(n * kPlaneCount);
  }
  float* plane(int index) { return storage.data() + static_cast<std::size_t>(index) * stride; }
};

// z = M^-1 g with M the pixel's block, solved in the basis (mean of r, s) x (chroma of r):
// the chroma part decouples with eigenvalue alpha + beta.
#define INTRINSIC_PRECONDITION(k, g0, g1, g2, g3, z0, z1, z2, z3)              \
  do {                                                                        \
    const float mean_ = ((g0) + (g1) + (g2)) * (1.0f / 3.0f);                 \
    const float zbar_ = pre_gamma[k] * mean_ - pre_m[k] * (g3);               \
    (z3) = pre_alpha[k] * (g3) - 3.0f * pre_m[k] * mean_;                     \
    (z0) = ((g0) - mean_) * pre_perp[k] + zbar_;                              \
    (z1) = ((g1) - mean_) * pre_perp[k] + zbar_;                              \
    (z2) = ((g2) - mean_) * pre_perp[k] + zbar_;                              \
  } while (false)

// Compiled twice, for AVX2 and for the baseline, and picked at run time: the sub-domain solves
// are where the solver spends its time.
__attribute__((target_clones("avx2", "default"))) void solve_tile(const QuadraticSystem& sys, LogLayers& x, int x0,
                                                                   int y0, int x1, int y1, int iterations,
                                                                   TileBuffers& t) {
  const int tw = x1 - x0, th = y1 - y0;
  const int pw = tw + 2;  // padded row stride
  const std::size_t padded = static_cast<std::size_t>(pw) * (th + 2);
  t.resize(padded);

  float* __restrict diag = t.plane(TileBuffers::kDiag);
  float* __restrict beta = t.plane(TileBuffers::kBeta);
  float* __restrict mm = t.plane(TileBuffers::kM);
  float* __restrict gamma = t.plane(TileBuffers::kGamma);
  float* __restrict ar_right = t.plane(TileBuffers::kArRight);
  float* __restrict ar_down = t.plane(TileBuffers::kArDown);
  float* __restrict as_right = t.plane(TileBuffers::kAsRight);
  float* __restrict as_down = t.plane(TileBuffers::kAsDown);
  float* __restrict pre_perp = t.plane(TileBuffers::kPrePerp);
  float* __restrict pre_gamma = t.plane(TileBuffers::kPreGamma);
  float* __restrict pre_m = t.plane(TileBuffers::kPreM);
  float* __restrict pre_alpha = t.plane(TileBuffers::kPreAlpha);
  float* __restrict res[4], * __restrict z[4], * __restrict p[4], * __restrict q[4], * __restrict delta[4];
  for (int c = 0; c < 4; ++c) {
    res[c] = t.plane(TileBuffers::kRes0 + c);
    z[c] = t.plane(TileBuffers::kZ0 + c);
    p[c] = t.plane(TileBuffers::kP0 + c);
    q[c] = t.plane(TileBuffers::kQ0 + c);
    delta[c] = t.plane(TileBuffers::kDelta0 + c);
    // The search direction's zero border stands for the fixed neighbouring tiles.
    std::fill(p[c], p[c] + padded, 0.0f);
    std::fill(delta[c], delta[c] + padded, 0.0f);
  }

  const int w = sys.width, h = sys.height;
  double rz = 0.0;
  // Copy the tile's coefficients and compute the residual b - A x of the full system (the
  // neighbouring tiles' values enter here and stay fixed).
  for (int ly = 0; ly < th; ++ly) {
    const int gy = y0 + ly;
    for (int lx = 0; lx < tw; ++lx) {
      const int gx = x0 + lx;
      const std::size_t g = static_cast<std::size_t>(gy) * w + gx;
      const std::size_t k = static_cast<std::size_t>(ly + 1) * pw + (lx + 1);
      const float alpha = sys.alpha[g], b = sys.beta[g], m = sys.m[g], gm = sys.gamma[g];
      diag[k] = alpha;
      beta[k] = b;
      mm[k] = m;
      gamma[k] = gm;
      // Couplings to pixels outside the tile are left out: those neighbours are fixed.
      ar_right[k] = lx + 1 < tw ? sys.ar_right[g] : 0.0f;
      as_right[k] = lx + 1 < tw ? sys.as_right[g] : 0.0f;
      ar_down[k] = ly + 1 < th ? sys.ar_down[g] : 0.0f;
      as_down[k] = ly + 1 < th ? sys.as_down[g] : 0.0f;
      // Regularised so that pixels constrained by the fit alone (singular block) stay finite.
      const float ra = alpha * 1.0001f + 1e-6f, rg = gm * 1.0001f + 1e-6f;
      const float det = ra * rg - 3.0f * m * m;
      pre_perp[k] = 1.0f / (ra + b);
      pre_gamma[k] = rg / det;
      pre_m[k] = m / det;
      pre_alpha[k] = ra / det;

      float ax[4];
      const float xr[3] = {x.r[0][g], x.r[1][g], x.r[2][g]};
      const float xs = x.s[g];
      const float mean = (xr[0] + xr[1] + xr[2]) * (1.0f / 3.0f);
      for (int c = 0; c < 3; ++c) ax[c] = alpha * xr[c] + b * (xr[c] - mean) + m * xs;
      ax[3] = m * (xr[0] + xr[1] + xr[2]) + gm * xs;
      auto neighbour = [&](std::size_t j, float ar, float as) {
        for (int c = 0; c < 3; ++c) ax[c] -= ar * x.r[c][j];
        ax[3] -= as * x.s[j];
      };
      if (gx + 1 < w) neighbour(g + 1, sys.ar_right[g], sys.as_right[g]);
      if (gx > 0) neighbour(g - 1, sys.ar_right[g - 1], sys.as_right[g - 1]);
      if (gy + 1 < h) neighbour(g + w, sys.ar_down[g], sys.as_down[g]);
      if (gy > 0) neighbour(g - w, sys.ar_down[g - w], sys.as_down[g - w]);

      float rv[4], zv[4];
      for (int c = 0; c < 4; ++c) rv[c] = sys.rhs[c][g] - ax[c];
      INTRINSIC_PRECONDITION(k, rv[0], rv[1], rv[2], rv[3], zv[0], zv[1], zv[2], zv[3]);
      for (int c = 0; c < 4; ++c) {
        res[c][k] = rv[c];
        p[c][k] = zv[c];
        rz += static_cast<double>(rv[c]) * zv[c];
      }
    }
  }

  const double rz0 = rz;
  for (int it = 0; it < iterations && rz > 1e-30 && rz > 1e-14 * rz0; ++it) {
    // q = A_tile p, and p.q.
    double pq = 0.0;
    {
      const float* __restrict p0 = p[0], * __restrict p1 = p[1], * __restrict p2 = p[2], * __restrict p3 = p[3];
      float* __restrict q0 = q[0], * __restrict q1 = q[1], * __restrict q2 = q[2], * __restrict q3 = q[3];
      for (int ly = 1; ly <= th; ++ly) {
        const std::size_t row = static_cast<std::size_t>(ly) * pw;
        float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
        for (std::size_t k = row + 1; k <= row + tw; ++k) {
          const float v0 = p0[k], v1 = p1[k], v2 = p2[k], v3 = p3[k];
          const float mean = (v0 + v1 + v2) * (1.0f / 3.0f);
          const float arr = ar_right[k], arl = ar_right[k - 1], ard = ar_down[k], aru = ar_down[k - pw];
          const float d = diag[k], b = beta[k], m = mm[k];
          const float u0 = d * v0 + b * (v0 - mean) + m * v3 - arr * p0[k + 1] - arl * p0[k - 1] - ard * p0[k + pw] - aru * p0[k - pw];
          const float u1 = d * v1 + b * (v1 - mean) + m * v3 - arr * p1[k + 1] - arl * p1[k - 1] - ard * p1[k + pw] - aru * p1[k - pw];
          const float u2 = d * v2 + b * (v2 - mean) + m * v3 - arr * p2[k + 1] - arl * p2[k - 1] - ard * p2[k + pw] - aru * p2[k - pw];
          const float u3 = 3.0f * m * mean + gamma[k] * v3 - as_right[k] * p3[k + 1] - as_right[k - 1] * p3[k - 1] -
                           as_down[k] * p3[k + pw] - as_down[k - pw] * p3[k - pw];
          q0[k] = u0;
          q1[k] = u1;
          q2[k] = u2;
          q3[k] = u3;
          row_sum += v0 * u0 + v1 * u1 + v2 * u2 + v3 * u3;
        }
        pq += row_sum;
      }
    }
    if (!(pq > 0.0)) break;
    const float a = static_cast<float>(rz / pq);
    double rz_next = 0.0;
    float* __restrict d0 = delta[0], * __restrict d1 = delta[1], * __restrict d2 = delta[2], * __restrict d3 = delta[3];
    float* __restrict g0 = res[0], * __restrict g1 = res[1], * __restrict g2 = res[2], * __restrict g3 = res[3];
    float* __restrict z0 = z[0], * __restrict z1 = z[1], * __restrict z2 = z[2], * __restrict z3 = z[3];
    const float* __restrict p0 = p[0], * __restrict p1 = p[1], * __restrict p2 = p[2], * __restrict p3 = p[3];
    const float* __restrict q0 = q[0], * __restrict q1 = q[1], * __restrict q2 = q[2], * __restrict q3 = q[3];
    for (int ly = 1; ly <= th; ++ly) {
      const std::size_t row = static_cast<std::size_t>(ly) * pw;
      float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
      for (std::size_t k = row + 1; k <= row + tw; ++k) {
        d0[k] += a * p0[k];
        d1[k] += a * p1[k];
        d2[k] += a * p2[k];
        d3[k] += a * p3[k];
        const float e0 = g0[k] - a * q0[k], e1 = g1[k] - a * q1[k], e2 = g2[k] - a * q2[k], e3 = g3[k] - a * q3[k];
        g0[k] = e0;
        g1[k] = e1;
        g2[k] = e2;
        g3[k] = e3;
        float n0, n1, n2, n3;
        INTRINSIC_PRECONDITION(k, e0, e1, e2, e3, n0, n1, n2, n3);
        z0[k] = n0;
        z1[k] = n1;
        z2[k] = n2;
        z3[k] = n3;
        row_sum += e0 * n0 + e1 * n1 + e2 * n2 + e3 * n3;
      }
      rz_next += row_sum;
    }
    const float b = static_cast<float>(rz_next / rz);
    rz = rz_next;
    for (int ly = 1; ly <= th; ++ly) {
      const std::size_t row = static_cast<std::size_t>(ly) * pw;
      for (int c = 0; c < 4; ++c) {
        float* __restrict pc = p[c];
        const float* __restrict zc = z[c];
#pragma omp simd
        for (std::size_t k = row + 1; k <= row + tw; ++k) pc[k] = zc[k] + b * pc[k];
      }
    }
  }

  for (int ly = 0; ly < th; ++ly)
    for (int lx = 0; lx < tw; ++lx) {
      const std::size_t g = static_cast<std::size_t>(y0 + ly) * w + (x0 + lx);
      const std::size_t k = static_cast<std::size_t>(ly + 1) * pw + (lx + 1);
      for (int c = 0; c < 3; ++c) x.r[c][g] += delta[c][k];
      x.s[g] += delta[3][k];
    }
}

#undef INTRINSIC_PRECONDITION

}  // namespace

void schwarz_sweep(const QuadraticSystem& sys, LogLayers& x, int tile_size, int pcg_iterations, int offset) {
  // The tile grid starts at -offset, so the first row and column of tiles may be partial.
  offset %= tile_size;
  const int tiles_x = (sys.width + offset + tile_size - 1) / tile_size;
  const int tiles_y = (sys.height + offset + tile_size - 1) / tile_size;
  for (int colour = 0; colour < 2; ++colour) {
    // Tiles of one colour share no edge, so they can be solved at the same time.
    parallel_for(tiles_x * tiles_y, [&](std::int64_t first, std::int64_t last) {
      thread_local TileBuffers buffers;
      for (std::int64_t i = first; i < last; ++i) {
        const int tx = static_cast<int>(i % tiles_x), ty = static_cast<int>(i / tiles_x);
        if ((tx + ty) % 2 != colour) continue;
        const int x0 = std::max(0, tx * tile_size - offset), y0 = std::max(0, ty * tile_size - offset);
        const int x1 = std::min((tx + 1) * tile_size - offset, sys.width);
        const int y1 = std::min((ty + 1) * tile_size - offset, sys.height);
        if (x1 > x0 && y1 > y0) solve_tile(sys, x, x0, y0, x1, y1, pcg_iterations, buffers);
      }
    }, 1);
  }
}

double quadratic_value(const QuadraticSystem& sys, const LogLayers& x) {
  const int w = sys.width, h = sys.height;
  double value = 0.0;
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t k = static_cast<std::size_t>(y) * w + xx;
      const double r0 = x.r[0][k], r1 = x.r[1][k], r2 = x.r[2][k], s = x.s[k];
      const double mean = (r0 + r1 + r2) / 3.0;
      const double chroma2 = (r0 - mean) * (r0 - mean) + (r1 - mean) * (r1 - mean) + (r2 - mean) * (r2 - mean);
      // Diagonal blocks.
      value += 0.5 * (sys.alpha[k] * (r0 * r0 + r1 * r1 + r2 * r2) + sys.beta[k] * chroma2 +
                      2.0 * sys.m[k] * s * (r0 + r1 + r2) + sys.gamma[k] * s * s);
      // Each edge once: -a x_k x_j counted twice in 0.5 x^T A x.
      auto edge = [&](std::size_t j, double ar, double as) {
        value -= ar * (r0 * x.r[0][j] + r1 * x.r[1][j] + r2 * x.r[2][j]) + as * s * x.s[j];
      };
      if (xx + 1 < w) edge(k + 1, sys.ar_right[k], sys.as_right[k]);
      if (y + 1 < h) edge(k + w, sys.ar_down[k], sys.as_down[k]);
      value -= sys.rhs[0][k] * r0 + sys.rhs[1][k] * r1 + sys.rhs[2][k] * r2 + sys.rhs[3][k] * s;
    }
  return value;
}

}  // namespace intrinsic::solver::detail

namespace intrinsic::solver::detail {

void correct_strokes(const QuadraticSystem& sys, const IntrinsicEnergy& energy,
                     const IntrinsicEnergy::Auxiliaries& aux, LogLayers& x) {
  const std::size_t strokes = energy.strokes().size();
  if (strokes == 0) return;
  const int w = sys.width, h = sys.height;
  const float u = energy.options().w_user;
  // Per stroke: the Galerkin matrix G = D^T A D and gradient g = D^T (A x - b) of the surrogate
  // restricted to D = the four directions (r0, r1, r2, s) constant over the stroke's pixels, with
  // the stroke's own term left out for the components its auxiliary follows.
  std::vector<Eigen::Matrix4d> gram(strokes, Eigen::Matrix4d::Zero());
  std::vector<Eigen::Vector4d> gradient(strokes, Eigen::Vector4d::Zero());
  const auto& id = energy.stroke_id();
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t k = static_cast<std::size_t>(y) * w + xx;
      if (id[k] == 0) continue;
      const std::size_t i = id[k] - 1;
      const io::StrokeType type = energy.strokes()[i].type;
      if (type == io::StrokeType::kRecolor) continue;
      const float xr[3] = {x.r[0][k], x.r[1][k], x.r[2][k]};
      const float mean = (xr[0] + xr[1] + xr[2]) * (1.0f / 3.0f);
      double ax[4];
      for (int c = 0; c < 3; ++c) ax[c] = sys.alpha[k] * xr[c] + sys.beta[k] * (xr[c] - mean) + sys.m[k] * x.s[k];
      ax[3] = sys.m[k] * (xr[0] + xr[1] + xr[2]) + sys.gamma[k] * x.s[k];
      double inner_r = 0.0, inner_s = 0.0;  // couplings to neighbours in the same stroke
      auto neighbour = [&](std::size_t j, float ar, float as) {
        for (int c = 0; c < 3; ++c) ax[c] -= ar * x.r[c][j];
        ax[3] -= as * x.s[j];
        if (id[j] == id[k]) inner_r += ar, inner_s += as;
      };
      if (xx + 1 < w) neighbour(k + 1, sys.ar_right[k], sys.as_right[k]);
      if (xx > 0) neighbour(k - 1, sys.ar_right[k - 1], sys.as_right[k - 1]);
      if (y + 1 < h) neighbour(k + w, sys.ar_down[k], sys.as_down[k]);
      if (y > 0) neighbour(k - w, sys.ar_down[k - w], sys.as_down[k - w]);

      Eigen::Matrix4d& g = gram[i];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) g(a, b) += sys.beta[k] * ((a == b ? 1.0 : 0.0) - 1.0 / 3.0);
        g(a, a) += sys.alpha[k] - inner_r;
        g(a, 3) += sys.m[k];
        g(3, a) += sys.m[k];
      }
      g(3, 3) += sys.gamma[k] - inner_s;
      for (int c = 0; c < 4; ++c) gradient[i][c] += ax[c] - sys.rhs[c][k];
      // The stroke's own term moves with its auxiliary, so it is left out.
      const double uw = u * energy.stroke_weight()[k];
      if (type == io::StrokeType::kConstantShading) {
        g(3, 3) -= uw;
        gradient[i][3] -= uw * (x.s[k] - aux.stroke[i][3]);
      } else {
        for (int c = 0; c < 3; ++c) {
          g(c, c) -= uw;
          gradient[i][c] -= uw * (xr[c] - aux.stroke[i][c]);
        }
      }
    }
  std::vector<Eigen::Vector4f> step(strokes, Eigen::Vector4f::Zero());
  for (std::size_t i = 0; i < strokes; ++i) {
    // Regularised: a direction the surrogate does not constrain is not moved.
    const Eigen::Matrix4d g = gram[i] + 1e-9 * (1.0 + gram[i].diagonal().cwiseAbs().maxCoeff()) * Eigen::Matrix4d::Identity();
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(g);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) step[i] = (-ldlt.solve(gradient[i])).cast<float>();
  }
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (id[k] == 0) continue;
    const Eigen::Vector4f& t = step[id[k] - 1];
    for (int c = 0; c < 3; ++c) x.r[c][k] += t[c];
    x.s[k] += t[3];
  }
}

}  // namespace intrinsic::solver::detail
