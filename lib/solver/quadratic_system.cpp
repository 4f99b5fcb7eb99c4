#include "quadratic_system.hpp"

#include <algorithm>
#include <cmath>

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
  const auto& r = current.r;
  const auto& li = energy.log_image();

  // Edge couplings first: the diagonal needs all four edges of a pixel.
  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (std::int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * w + x;
        auto irls = [&](std::size_t j, float omega) {
          if (omega <= 0.0f) return 0.0f;
          float d2 = 0.0f;
          for (int c = 0; c < 3; ++c) d2 += (r[c][k] - r[c][j]) * (r[c][k] - r[c][j]);
          return sparsity * omega * energy.sparsity_weight(d2);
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

void solve_tile(const QuadraticSystem& sys, LogLayers& x, int x0, int y0, int x1, int y1,
                int iterations, TileBuffers& t) {
  const int tw = x1 - x0, th = y1 - y0;
  const int pw = tw + 2;  // padded row stride
  const std::size_t padded = static_cast<std::size_t>(pw) * (th + 2);
  t.resize(padded);
  std::fill(t.storage.begin(), t.storage.begin() + static_cast<std::ptrdiff_t>(padded * TileBuffers::kPlaneCount), 0.0f);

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
      if (lx + 1 < tw) ar_right[k] = sys.ar_right[g], as_right[k] = sys.as_right[g];
      if (ly + 1 < th) ar_down[k] = sys.ar_down[g], as_down[k] = sys.as_down[g];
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
    for (int ly = 1; ly <= th; ++ly) {
      const std::size_t row = static_cast<std::size_t>(ly) * pw;
      float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
      for (std::size_t k = row + 1; k <= row + tw; ++k) {
        const float p0 = p[0][k], p1 = p[1][k], p2 = p[2][k], ps = p[3][k];
        const float mean = (p0 + p1 + p2) * (1.0f / 3.0f);
        const float arr = ar_right[k], arl = ar_right[k - 1], ard = ar_down[k], aru = ar_down[k - pw];
        const float d = diag[k], b = beta[k], m = mm[k];
        const float q0 = d * p0 + b * (p0 - mean) + m * ps - arr * p[0][k + 1] - arl * p[0][k - 1] -
                         ard * p[0][k + pw] - aru * p[0][k - pw];
        const float q1 = d * p1 + b * (p1 - mean) + m * ps - arr * p[1][k + 1] - arl * p[1][k - 1] -
                         ard * p[1][k + pw] - aru * p[1][k - pw];
        const float q2 = d * p2 + b * (p2 - mean) + m * ps - arr * p[2][k + 1] - arl * p[2][k - 1] -
                         ard * p[2][k + pw] - aru * p[2][k - pw];
        const float q3 = 3.0f * m * mean + gamma[k] * ps - as_right[k] * p[3][k + 1] -
                         as_right[k - 1] * p[3][k - 1] - as_down[k] * p[3][k + pw] - as_down[k - pw] * p[3][k - pw];
        q[0][k] = q0;
        q[1][k] = q1;
        q[2][k] = q2;
        q[3][k] = q3;
        row_sum += p0 * q0 + p1 * q1 + p2 * q2 + ps * q3;
      }
      pq += row_sum;
    }
    if (!(pq > 0.0)) break;
    const float a = static_cast<float>(rz / pq);
    double rz_next = 0.0;
    for (int ly = 1; ly <= th; ++ly) {
      const std::size_t row = static_cast<std::size_t>(ly) * pw;
      float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
      for (std::size_t k = row + 1; k <= row + tw; ++k) {
        float rv[4], zv[4];
        for (int c = 0; c < 4; ++c) {
          delta[c][k] += a * p[c][k];
          rv[c] = res[c][k] - a * q[c][k];
          res[c][k] = rv[c];
        }
        INTRINSIC_PRECONDITION(k, rv[0], rv[1], rv[2], rv[3], zv[0], zv[1], zv[2], zv[3]);
        for (int c = 0; c < 4; ++c) z[c][k] = zv[c];
        row_sum += rv[0] * zv[0] + rv[1] * zv[1] + rv[2] * zv[2] + rv[3] * zv[3];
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

void correct_stroke_levels(const QuadraticSystem& sys, const IntrinsicEnergy& energy,
                           const IntrinsicEnergy::Auxiliaries& aux, LogLayers& x) {
  const std::size_t strokes = energy.strokes().size();
  if (strokes == 0) return;
  const int w = sys.width, h = sys.height;
  const float u = energy.options().w_user;
  // Direction per stroke on (each r channel, s).
  std::vector<float> dr(strokes, 0.0f), ds(strokes, 0.0f);
  for (std::size_t i = 0; i < strokes; ++i) {
    switch (energy.strokes()[i].type) {
      case io::StrokeType::kConstantShading: ds[i] = 1.0f, dr[i] = -1.0f; break;
      case io::StrokeType::kConstantReflectance: ds[i] = -1.0f, dr[i] = 1.0f; break;
      case io::StrokeType::kRecolor: break;
    }
  }
  // Directional derivative g and curvature h of the surrogate, without the stroke's own term.
  std::vector<double> g(strokes, 0.0), curvature(strokes, 0.0);
  const auto& id = energy.stroke_id();
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t k = static_cast<std::size_t>(y) * w + xx;
      if (id[k] == 0) continue;
      const std::size_t i = id[k] - 1;
      if (ds[i] == 0.0f) continue;
      const float xr[3] = {x.r[0][k], x.r[1][k], x.r[2][k]};
      const float mean = (xr[0] + xr[1] + xr[2]) * (1.0f / 3.0f);
      double ax[4];
      for (int c = 0; c < 3; ++c) ax[c] = sys.alpha[k] * xr[c] + sys.beta[k] * (xr[c] - mean) + sys.m[k] * x.s[k];
      ax[3] = sys.m[k] * (xr[0] + xr[1] + xr[2]) + sys.gamma[k] * x.s[k];
      double ad_r = sys.alpha[k] * dr[i] + sys.m[k] * ds[i];
      double ad_s = 3.0 * sys.m[k] * dr[i] + sys.gamma[k] * ds[i];
      auto neighbour = [&](std::size_t j, float ar, float as) {
        for (int c = 0; c < 3; ++c) ax[c] -= ar * x.r[c][j];
        ax[3] -= as * x.s[j];
        if (id[j] == id[k]) ad_r -= ar * dr[i], ad_s -= as * ds[i];
      };
      if (xx + 1 < w) neighbour(k + 1, sys.ar_right[k], sys.as_right[k]);
      if (xx > 0) neighbour(k - 1, sys.ar_right[k - 1], sys.as_right[k - 1]);
      if (y + 1 < h) neighbour(k + w, sys.ar_down[k], sys.as_down[k]);
      if (y > 0) neighbour(k - w, sys.ar_down[k - w], sys.as_down[k - w]);
      double gk = 0.0;
      for (int c = 0; c < 3; ++c) gk += dr[i] * (ax[c] - sys.rhs[c][k]);
      gk += ds[i] * (ax[3] - sys.rhs[3][k]);
      double hk = 3.0 * dr[i] * ad_r + ds[i] * ad_s;
      // The stroke's own term moves with its auxiliary, so it is left out.
      const double uw = u * energy.stroke_weight()[k];
      if (energy.strokes()[i].type == io::StrokeType::kConstantShading) {
        gk -= uw * (x.s[k] - aux.stroke[i][3]) * ds[i];
        hk -= uw * ds[i] * ds[i];
      } else {
        for (int c = 0; c < 3; ++c) gk -= uw * (xr[c] - aux.stroke[i][c]) * dr[i];
        hk -= 3.0 * uw * dr[i] * dr[i];
      }
      g[i] += gk;
      curvature[i] += hk;
    }
  std::vector<float> step(strokes, 0.0f);
  for (std::size_t i = 0; i < strokes; ++i)
    if (curvature[i] > 0.0) step[i] = static_cast<float>(-g[i] / curvature[i]);
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (id[k] == 0) continue;
    const float t = step[id[k] - 1];
    for (int c = 0; c < 3; ++c) x.r[c][k] += t * dr[id[k] - 1];
    x.s[k] += t * ds[id[k] - 1];
  }
}

}  // namespace intrinsic::solver::detail
