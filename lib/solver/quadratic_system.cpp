#include "quadratic_system.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "fast_math.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::solver::detail {

void PaddedLayers::load(const LogLayers& layers) {
  if (grid.width != layers.width || grid.height != layers.height) {
    grid = {layers.width, layers.height};
    for (auto& plane : planes) plane.assign(grid.size(), 0.0f);
  }
  for (int y = 0; y < grid.height; ++y) {
    const std::size_t from = static_cast<std::size_t>(y) * grid.width, to = grid.index(0, y);
    for (int c = 0; c < 3; ++c) std::copy_n(layers.r[c].data() + from, grid.width, planes[c].data() + to);
    std::copy_n(layers.s.data() + from, grid.width, planes[3].data() + to);
  }
}

void PaddedLayers::store(LogLayers& layers) const {
  if (layers.width != grid.width || layers.height != grid.height) layers = LogLayers(grid.width, grid.height);
  for (int y = 0; y < grid.height; ++y) {
    const std::size_t from = grid.index(0, y), to = static_cast<std::size_t>(y) * grid.width;
    for (int c = 0; c < 3; ++c) std::copy_n(planes[c].data() + from, grid.width, layers.r[c].data() + to);
    std::copy_n(planes[3].data() + from, grid.width, layers.s.data() + to);
  }
}

void QuadraticSystem::resize(int width, int height) {
  if (grid.width == width && grid.height == height) return;
  grid = {width, height};
  for (auto* plane : {&alpha, &beta, &m, &gamma, &ar_right, &ar_down, &as_right, &as_down, &pre_perp, &pre_gamma,
                      &pre_m, &pre_alpha})
    plane->assign(grid.size(), 0.0f);
  for (auto& plane : rhs) plane.assign(grid.size(), 0.0f);
}

void assemble(const IntrinsicEnergy& energy, const LogLayers& current,
              const IntrinsicEnergy::Auxiliaries& aux, QuadraticSystem& sys) {
  const IntrinsicOptions& o = energy.options();
  const int w = energy.width(), h = energy.height();
  sys.resize(w, h);
  const std::size_t stride = sys.grid.stride();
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
      const std::size_t out = sys.grid.index(0, static_cast<int>(y));
      const float* __restrict r0 = r[0].data() + row;
      const float* __restrict r1 = r[1].data() + row;
      const float* __restrict r2 = r[2].data() + row;
      const float* __restrict chroma_right = energy.chroma_weight_right().data() + row;
      const float* __restrict chroma_down = energy.chroma_weight_down().data() + row;
      const float* __restrict shading_right = energy.shading_weight_right().data() + row;
      const float* __restrict shading_down = energy.shading_weight_down().data() + row;
      float* __restrict ar_right = sys.ar_right.data() + out;
      float* __restrict ar_down = sys.ar_down.data() + out;
      float* __restrict as_right = sys.as_right.data() + out;
      float* __restrict as_down = sys.as_down.data() + out;
      // Edge weights are 0 where an edge leaves the grid; the last row's down edges read their
      // own pixel instead, harmlessly.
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

  const bool has_model = energy.has_model();
  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (std::int64_t y = y0; y < y1; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * w;
      const std::size_t out = sys.grid.index(0, static_cast<int>(y));
      const float* __restrict m_in = energy.fit_weight().data() + row;
      const float* __restrict i0 = li[0].data() + row;
      const float* __restrict i1 = li[1].data() + row;
      const float* __restrict i2 = li[2].data() + row;
      const float* __restrict arr = sys.ar_right.data() + out;
      const float* __restrict ard = sys.ar_down.data() + out;
      const float* __restrict asr = sys.as_right.data() + out;
      const float* __restrict asd = sys.as_down.data() + out;
      float* __restrict alpha = sys.alpha.data() + out;
      float* __restrict beta = sys.beta.data() + out;
      float* __restrict mm = sys.m.data() + out;
      float* __restrict gamma = sys.gamma.data() + out;
      float* __restrict b0 = sys.rhs[0].data() + out;
      float* __restrict b1 = sys.rhs[1].data() + out;
      float* __restrict b2 = sys.rhs[2].data() + out;
      float* __restrict b3 = sys.rhs[3].data() + out;
      // Fit (eq. 4), chroma and the edges' diagonal; the padding makes the left and upper
      // neighbours' couplings readable (and zero) everywhere.
#pragma omp simd
      for (int x = 0; x < w; ++x) {
        const float m = m_in[x];
        const float ar = arr[x] + arr[x - 1] + ard[x] + ard[static_cast<std::ptrdiff_t>(x) - static_cast<std::ptrdiff_t>(stride)];
        const float as = asr[x] + asr[x - 1] + asd[x] + asd[static_cast<std::ptrdiff_t>(x) - static_cast<std::ptrdiff_t>(stride)];
        const float bt = chroma * m;
        const float mean_i = (i0[x] + i1[x] + i2[x]) * (1.0f / 3.0f);
        alpha[x] = m + ar;
        gamma[x] = 3.0f * m + as;
        beta[x] = bt;
        mm[x] = m;
        b0[x] = m * i0[x] + bt * (i0[x] - mean_i);
        b1[x] = m * i1[x] + bt * (i1[x] - mean_i);
        b2[x] = m * i2[x] + bt * (i2[x] - mean_i);
        b3[x] = m * (i0[x] + i1[x] + i2[x]);
      }
      // The long-range prior towards each chroma bin's mean, the strokes and the model.
      for (int x = 0; x < w; ++x) {
        const std::size_t k = row + x;
        if (const std::int32_t bin = energy.chroma_bin()[k]; bin >= 0) {
          const float g = global * m_in[x];
          alpha[x] += g;
          b0[x] += g * aux.bin[bin][0];
          b1[x] += g * aux.bin[bin][1];
          b2[x] += g * aux.bin[bin][2];
        }
        if (const std::uint8_t id = energy.stroke_id()[k]; id > 0) {
          const float u = o.w_user * energy.stroke_weight()[k];
          const Eigen::Vector4f& a = aux.stroke[id - 1];
          if (energy.strokes()[id - 1].type == io::StrokeType::kConstantShading) {
            gamma[x] += u;
            b3[x] += u * a[3];
          } else {
            alpha[x] += u;
            b0[x] += u * a[0];
            b1[x] += u * a[1];
            b2[x] += u * a[2];
          }
        }
        if (has_model) {
          const float stab = o.w_stab * energy.model_confidence()[k];
          alpha[x] += stab;
          b0[x] += stab * energy.model()[0][k];
          b1[x] += stab * energy.model()[1][k];
          b2[x] += stab * energy.model()[2][k];
        }
      }
      float* __restrict pre_perp = sys.pre_perp.data() + out;
      float* __restrict pre_gamma = sys.pre_gamma.data() + out;
      float* __restrict pre_m = sys.pre_m.data() + out;
      float* __restrict pre_alpha = sys.pre_alpha.data() + out;
#pragma omp simd
      for (int x = 0; x < w; ++x) {
        // Regularised so that pixels constrained by the fit alone (a singular block) stay finite.
        const float a = alpha[x] * 1.0001f + 1e-6f, g = gamma[x] * 1.0001f + 1e-6f, m = mm[x];
        const float inverse_det = 1.0f / (a * g - 3.0f * m * m);
        pre_perp[x] = 1.0f / (a + beta[x]);
        pre_gamma[x] = g * inverse_det;
        pre_m[x] = m * inverse_det;
        pre_alpha[x] = a * inverse_det;
      }
    }
  });
}

namespace {

// Per-thread vectors of one tile's sub-problem on the tile's own grid padded by one pixel of
// zeros: the zero border of the search direction stands for the fixed neighbouring tiles.
struct TileBuffers {
  enum Plane { kRes0 = 0, kZ0 = 4, kP0 = 8, kQ0 = 12, kDelta0 = 16, kPlaneCount = 20 };
  std::vector<float> storage;
  std::size_t stride = 0;

  void resize(std::size_t n) {
    stride = n;
    if (storage.size() < n * kPlaneCount) storage.resize(n * kPlaneCount);
  }
  float* plane(int index) { return storage.data() + static_cast<std::size_t>(index) * stride; }
};

// z = M^-1 g with M the pixel's block (QuadraticSystem's pre_* planes).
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
__attribute__((target_clones("avx2", "default"))) void solve_tile(const QuadraticSystem& sys, PaddedLayers& x,
                                                                   int x0, int y0, int x1, int y1, int iterations,
                                                                   TileBuffers& t) {
  const int tw = x1 - x0, th = y1 - y0;
  const std::ptrdiff_t pw = tw + 2;                                   // tile row stride
  const auto gs = static_cast<std::ptrdiff_t>(sys.grid.stride());  // system row stride
  const std::size_t padded = static_cast<std::size_t>(pw) * (th + 2);
  t.resize(padded);
  float* res[4], * z[4], * p[4], * q[4], * delta[4];
  for (int c = 0; c < 4; ++c) {
    res[c] = t.plane(TileBuffers::kRes0 + c);
    z[c] = t.plane(TileBuffers::kZ0 + c);
    p[c] = t.plane(TileBuffers::kP0 + c);
    q[c] = t.plane(TileBuffers::kQ0 + c);
    delta[c] = t.plane(TileBuffers::kDelta0 + c);
    std::fill(p[c], p[c] + padded, 0.0f);
    std::fill(delta[c], delta[c] + padded, 0.0f);
  }
  // Global coefficients, indexed by the system's padded index g.
  const float* __restrict alpha = sys.alpha.data();
  const float* __restrict beta = sys.beta.data();
  const float* __restrict mm = sys.m.data();
  const float* __restrict gamma = sys.gamma.data();
  const float* __restrict ar_right = sys.ar_right.data();
  const float* __restrict ar_down = sys.ar_down.data();
  const float* __restrict as_right = sys.as_right.data();
  const float* __restrict as_down = sys.as_down.data();
  const float* __restrict pre_perp = sys.pre_perp.data();
  const float* __restrict pre_gamma = sys.pre_gamma.data();
  const float* __restrict pre_m = sys.pre_m.data();
  const float* __restrict pre_alpha = sys.pre_alpha.data();
  const float* __restrict x0p = x.planes[0].data();
  const float* __restrict x1p = x.planes[1].data();
  const float* __restrict x2p = x.planes[2].data();
  const float* __restrict x3p = x.planes[3].data();
  const float* __restrict rhs0 = sys.rhs[0].data();
  const float* __restrict rhs1 = sys.rhs[1].data();
  const float* __restrict rhs2 = sys.rhs[2].data();
  const float* __restrict rhs3 = sys.rhs[3].data();

  // The residual b - A x of the full system (the neighbouring tiles' values enter here and
  // stay fixed), preconditioned as the first search direction.
  double rz = 0.0;
  {
    float* __restrict g0 = res[0], * __restrict g1 = res[1], * __restrict g2 = res[2], * __restrict g3 = res[3];
    float* __restrict d0 = p[0], * __restrict d1 = p[1], * __restrict d2 = p[2], * __restrict d3 = p[3];
    for (int ly = 0; ly < th; ++ly) {
      const auto base = static_cast<std::ptrdiff_t>(sys.grid.index(x0, y0 + ly));
      const std::ptrdiff_t local = (ly + 1) * pw + 1;
      float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
      for (int lx = 0; lx < tw; ++lx) {
        const std::ptrdiff_t g = base + lx, l = local + lx;
        const float arr = ar_right[g], arl = ar_right[g - 1], ard = ar_down[g], aru = ar_down[g - gs];
        const float asr = as_right[g], asl = as_right[g - 1], asd = as_down[g], asu = as_down[g - gs];
        const float v0 = x0p[g], v1 = x1p[g], v2 = x2p[g], v3 = x3p[g];
        const float mean = (v0 + v1 + v2) * (1.0f / 3.0f);
        const float a = alpha[g], b = beta[g], m = mm[g];
        const float e0 = rhs0[g] - (a * v0 + b * (v0 - mean) + m * v3 - arr * x0p[g + 1] - arl * x0p[g - 1] -
                                    ard * x0p[g + gs] - aru * x0p[g - gs]);
        const float e1 = rhs1[g] - (a * v1 + b * (v1 - mean) + m * v3 - arr * x1p[g + 1] - arl * x1p[g - 1] -
                                    ard * x1p[g + gs] - aru * x1p[g - gs]);
        const float e2 = rhs2[g] - (a * v2 + b * (v2 - mean) + m * v3 - arr * x2p[g + 1] - arl * x2p[g - 1] -
                                    ard * x2p[g + gs] - aru * x2p[g - gs]);
        const float e3 = rhs3[g] - (3.0f * m * mean + gamma[g] * v3 - asr * x3p[g + 1] - asl * x3p[g - 1] -
                                    asd * x3p[g + gs] - asu * x3p[g - gs]);
        float n0, n1, n2, n3;
        INTRINSIC_PRECONDITION(g, e0, e1, e2, e3, n0, n1, n2, n3);
        g0[l] = e0;
        g1[l] = e1;
        g2[l] = e2;
        g3[l] = e3;
        d0[l] = n0;
        d1[l] = n1;
        d2[l] = n2;
        d3[l] = n3;
        row_sum += e0 * n0 + e1 * n1 + e2 * n2 + e3 * n3;
      }
      rz += row_sum;
    }
  }

  const double rz0 = rz;
  for (int it = 0; it < iterations && rz > 1e-30 && rz > 1e-14 * rz0; ++it) {
    // q = A_tile p, and p.q. Couplings across the tile border meet p's zero border.
    double pq = 0.0;
    {
      const float* __restrict p0 = p[0], * __restrict p1 = p[1], * __restrict p2 = p[2], * __restrict p3 = p[3];
      float* __restrict q0 = q[0], * __restrict q1 = q[1], * __restrict q2 = q[2], * __restrict q3 = q[3];
      for (int ly = 0; ly < th; ++ly) {
        const auto base = static_cast<std::ptrdiff_t>(sys.grid.index(x0, y0 + ly));
        const std::ptrdiff_t local = (ly + 1) * pw + 1;
        float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
        for (int lx = 0; lx < tw; ++lx) {
          const std::ptrdiff_t g = base + lx, l = local + lx;
          const float v0 = p0[l], v1 = p1[l], v2 = p2[l], v3 = p3[l];
          const float mean = (v0 + v1 + v2) * (1.0f / 3.0f);
          const float arr = ar_right[g], arl = ar_right[g - 1], ard = ar_down[g], aru = ar_down[g - gs];
          const float a = alpha[g], b = beta[g], m = mm[g];
          const float u0 = a * v0 + b * (v0 - mean) + m * v3 - arr * p0[l + 1] - arl * p0[l - 1] - ard * p0[l + pw] -
                           aru * p0[l - pw];
          const float u1 = a * v1 + b * (v1 - mean) + m * v3 - arr * p1[l + 1] - arl * p1[l - 1] - ard * p1[l + pw] -
                           aru * p1[l - pw];
          const float u2 = a * v2 + b * (v2 - mean) + m * v3 - arr * p2[l + 1] - arl * p2[l - 1] - ard * p2[l + pw] -
                           aru * p2[l - pw];
          const float u3 = 3.0f * m * mean + gamma[g] * v3 - as_right[g] * p3[l + 1] - as_right[g - 1] * p3[l - 1] -
                           as_down[g] * p3[l + pw] - as_down[g - gs] * p3[l - pw];
          q0[l] = u0;
          q1[l] = u1;
          q2[l] = u2;
          q3[l] = u3;
          row_sum += v0 * u0 + v1 * u1 + v2 * u2 + v3 * u3;
        }
        pq += row_sum;
      }
    }
    if (!(pq > 0.0)) break;
    const float a = static_cast<float>(rz / pq);
    double rz_next = 0.0;
    {
      float* __restrict d0 = delta[0], * __restrict d1 = delta[1], * __restrict d2 = delta[2], * __restrict d3 = delta[3];
      float* __restrict g0 = res[0], * __restrict g1 = res[1], * __restrict g2 = res[2], * __restrict g3 = res[3];
      float* __restrict z0 = z[0], * __restrict z1 = z[1], * __restrict z2 = z[2], * __restrict z3 = z[3];
      const float* __restrict p0 = p[0], * __restrict p1 = p[1], * __restrict p2 = p[2], * __restrict p3 = p[3];
      const float* __restrict q0 = q[0], * __restrict q1 = q[1], * __restrict q2 = q[2], * __restrict q3 = q[3];
      for (int ly = 0; ly < th; ++ly) {
        const auto base = static_cast<std::ptrdiff_t>(sys.grid.index(x0, y0 + ly));
        const std::ptrdiff_t local = (ly + 1) * pw + 1;
        float row_sum = 0.0f;
#pragma omp simd reduction(+ : row_sum)
        for (int lx = 0; lx < tw; ++lx) {
          const std::ptrdiff_t g = base + lx, l = local + lx;
          d0[l] += a * p0[l];
          d1[l] += a * p1[l];
          d2[l] += a * p2[l];
          d3[l] += a * p3[l];
          const float e0 = g0[l] - a * q0[l], e1 = g1[l] - a * q1[l], e2 = g2[l] - a * q2[l], e3 = g3[l] - a * q3[l];
          g0[l] = e0;
          g1[l] = e1;
          g2[l] = e2;
          g3[l] = e3;
          float n0, n1, n2, n3;
          INTRINSIC_PRECONDITION(g, e0, e1, e2, e3, n0, n1, n2, n3);
          z0[l] = n0;
          z1[l] = n1;
          z2[l] = n2;
          z3[l] = n3;
          row_sum += e0 * n0 + e1 * n1 + e2 * n2 + e3 * n3;
        }
        rz_next += row_sum;
      }
    }
    const float b = static_cast<float>(rz_next / rz);
    rz = rz_next;
    for (int ly = 0; ly < th; ++ly) {
      const std::ptrdiff_t local = (ly + 1) * pw + 1;
      for (int c = 0; c < 4; ++c) {
        float* __restrict pc = p[c] + local;
        const float* __restrict zc = z[c] + local;
#pragma omp simd
        for (int lx = 0; lx < tw; ++lx) pc[lx] = zc[lx] + b * pc[lx];
      }
    }
  }

  for (int ly = 0; ly < th; ++ly) {
    const std::size_t base = sys.grid.index(x0, y0 + ly);
    const std::ptrdiff_t local = (ly + 1) * pw + 1;
    for (int c = 0; c < 4; ++c) {
      float* __restrict xc = x.planes[c].data() + base;
      const float* __restrict dc = delta[c] + local;
#pragma omp simd
      for (int lx = 0; lx < tw; ++lx) xc[lx] += dc[lx];
    }
  }
}

#undef INTRINSIC_PRECONDITION

}  // namespace

void schwarz_sweep(const QuadraticSystem& sys, PaddedLayers& x, int tile_size, int pcg_iterations, int offset) {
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
        if (x1 > x0 && y1 > y0) solve_tile(sys, x, x0, y0, x1, y1, pcg_iterations, buffers);
      }
    }, 1);
  }
}

void correct_strokes(const QuadraticSystem& sys, const IntrinsicEnergy& energy,
                     const IntrinsicEnergy::Auxiliaries& aux, PaddedLayers& x) {
  const std::size_t strokes = energy.strokes().size();
  if (strokes == 0) return;
  const int w = sys.grid.width, h = sys.grid.height;
  const auto gs = static_cast<std::ptrdiff_t>(sys.grid.stride());
  const float u = energy.options().w_user;
  const auto& id = energy.stroke_id();
  const auto& xp = x.planes;
  // Per stroke: the Galerkin matrix G = D^T A D and gradient g = D^T (A x - b) of the surrogate
  // restricted to D = the four directions (r0, r1, r2, s) constant over the stroke's pixels, with
  // the stroke's own term left out for the components its auxiliary follows.
  std::vector<Eigen::Matrix4d> gram(strokes, Eigen::Matrix4d::Zero());
  std::vector<Eigen::Vector4d> gradient(strokes, Eigen::Vector4d::Zero());
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t k = static_cast<std::size_t>(y) * w + xx;
      if (id[k] == 0) continue;
      const std::size_t i = id[k] - 1;
      const io::StrokeType type = energy.strokes()[i].type;
      if (type == io::StrokeType::kRecolor) continue;
      const auto g = static_cast<std::ptrdiff_t>(sys.grid.index(xx, y));
      const float v[4] = {xp[0][g], xp[1][g], xp[2][g], xp[3][g]};
      const float mean = (v[0] + v[1] + v[2]) * (1.0f / 3.0f);
      double ax[4];
      for (int c = 0; c < 3; ++c) ax[c] = sys.alpha[g] * v[c] + sys.beta[g] * (v[c] - mean) + sys.m[g] * v[3];
      ax[3] = sys.m[g] * (v[0] + v[1] + v[2]) + sys.gamma[g] * v[3];
      double inner_r = 0.0, inner_s = 0.0;  // couplings to neighbours in the same stroke
      auto neighbour = [&](std::ptrdiff_t j, std::size_t jk, bool inside, float ar, float as) {
        for (int c = 0; c < 3; ++c) ax[c] -= ar * xp[c][j];
        ax[3] -= as * xp[3][j];
        if (inside && id[jk] == id[k]) inner_r += ar, inner_s += as;
      };
      neighbour(g + 1, k + 1, xx + 1 < w, sys.ar_right[g], sys.as_right[g]);
      neighbour(g - 1, k - 1, xx > 0, sys.ar_right[g - 1], sys.as_right[g - 1]);
      neighbour(g + gs, k + w, y + 1 < h, sys.ar_down[g], sys.as_down[g]);
      neighbour(g - gs, k - w, y > 0, sys.ar_down[g - gs], sys.as_down[g - gs]);

      Eigen::Matrix4d& gm = gram[i];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) gm(a, b) += sys.beta[g] * ((a == b ? 1.0 : 0.0) - 1.0 / 3.0);
        gm(a, a) += sys.alpha[g] - inner_r;
        gm(a, 3) += sys.m[g];
        gm(3, a) += sys.m[g];
      }
      gm(3, 3) += sys.gamma[g] - inner_s;
      for (int c = 0; c < 4; ++c) gradient[i][c] += ax[c] - sys.rhs[c][g];
      // The stroke's own term moves with its auxiliary, so it is left out.
      const double uw = u * energy.stroke_weight()[k];
      if (type == io::StrokeType::kConstantShading) {
        gm(3, 3) -= uw;
        gradient[i][3] -= uw * (v[3] - aux.stroke[i][3]);
      } else {
        for (int c = 0; c < 3; ++c) {
          gm(c, c) -= uw;
          gradient[i][c] -= uw * (v[c] - aux.stroke[i][c]);
        }
      }
    }
  std::vector<Eigen::Vector4f> step(strokes, Eigen::Vector4f::Zero());
  for (std::size_t i = 0; i < strokes; ++i) {
    // Regularised: a direction the surrogate does not constrain is not moved.
    const Eigen::Matrix4d gm =
        gram[i] + 1e-9 * (1.0 + gram[i].diagonal().cwiseAbs().maxCoeff()) * Eigen::Matrix4d::Identity();
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(gm);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) step[i] = (-ldlt.solve(gradient[i])).cast<float>();
  }
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t k = static_cast<std::size_t>(y) * w + xx;
      if (id[k] == 0) continue;
      const std::size_t g = sys.grid.index(xx, y);
      for (int c = 0; c < 4; ++c) x.planes[c][g] += step[id[k] - 1][c];
    }
}

double quadratic_value(const QuadraticSystem& sys, const PaddedLayers& x) {
  const int w = sys.grid.width, h = sys.grid.height;
  const std::size_t gs = sys.grid.stride();
  const auto& xp = x.planes;
  double value = 0.0;
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t g = sys.grid.index(xx, y);
      const double r0 = xp[0][g], r1 = xp[1][g], r2 = xp[2][g], s = xp[3][g];
      const double mean = (r0 + r1 + r2) / 3.0;
      const double chroma2 = (r0 - mean) * (r0 - mean) + (r1 - mean) * (r1 - mean) + (r2 - mean) * (r2 - mean);
      // Diagonal blocks.
      value += 0.5 * (sys.alpha[g] * (r0 * r0 + r1 * r1 + r2 * r2) + sys.beta[g] * chroma2 +
                      2.0 * sys.m[g] * s * (r0 + r1 + r2) + sys.gamma[g] * s * s);
      // Each edge once: -a x_k x_j counted twice in 0.5 x^T A x.
      auto edge = [&](std::size_t j, double ar, double as) {
        value -= ar * (r0 * xp[0][j] + r1 * xp[1][j] + r2 * xp[2][j]) + as * s * xp[3][j];
      };
      edge(g + 1, sys.ar_right[g], sys.as_right[g]);
      edge(g + gs, sys.ar_down[g], sys.as_down[g]);
      value -= sys.rhs[0][g] * r0 + sys.rhs[1][g] * r1 + sys.rhs[2][g] * r2 + sys.rhs[3][g] * s;
    }
  return value;
}

}  // namespace intrinsic::solver::detail
