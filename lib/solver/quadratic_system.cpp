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

namespace {

// Row y's edge couplings: of r by the IRLS weight (eq. 6) of the reflectance difference across
// the edge at `current`, of s by the shading smoothness weight.
[[gnu::always_inline]] inline void assemble_edges(const IntrinsicEnergy& energy, const LogLayers& current, int y,
                                                  QuadraticSystem& sys) {
  const IntrinsicOptions& o = energy.options();
  const int w = energy.width(), h = energy.height();
  const float sparsity = o.w_reg * o.w_sparsity;
  const float smooth = o.w_reg * o.w_shading;
  const float delta2 = o.delta * o.delta;
  const std::size_t row = static_cast<std::size_t>(y) * w;
  const std::size_t out = sys.grid.index(0, y);
  const float* __restrict r0 = current.r[0].data() + row;
  const float* __restrict r1 = current.r[1].data() + row;
  const float* __restrict r2 = current.r[2].data() + row;
  const float* __restrict chroma_right = energy.chroma_weight_right().data() + row;
  const float* __restrict chroma_down = energy.chroma_weight_down().data() + row;
  const float* __restrict shading_right = energy.shading_weight_right().data() + row;
  const float* __restrict shading_down = energy.shading_weight_down().data() + row;
  float* __restrict ar_right = sys.ar_right.data() + out;
  float* __restrict ar_down = sys.ar_down.data() + out;
  float* __restrict as_right = sys.as_right.data() + out;
  float* __restrict as_down = sys.as_down.data() + out;
  // Edge weights are 0 where an edge leaves the grid; the last row's down edges read their own
  // pixel instead, harmlessly.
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

// Row y's diagonal blocks and right-hand side from the fit (eq. 4), the chroma term and the sum
// of each pixel's edge couplings (the padding makes the left and upper neighbours' couplings
// readable, and zero, everywhere).
[[gnu::always_inline]] inline void assemble_fit(const IntrinsicEnergy& energy, int y, QuadraticSystem& sys) {
  const int w = energy.width();
  const float chroma = energy.options().w_reg * energy.options().w_chroma;
  const auto& li = energy.log_image();
  const std::size_t row = static_cast<std::size_t>(y) * w;
  const std::size_t out = sys.grid.index(0, y);
  const auto stride = static_cast<std::ptrdiff_t>(sys.grid.stride());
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
#pragma omp simd
  for (int x = 0; x < w; ++x) {
    const float m = m_in[x];
    const float ar = arr[x] + arr[x - 1] + ard[x] + ard[static_cast<std::ptrdiff_t>(x) - stride];
    const float as = asr[x] + asr[x - 1] + asd[x] + asd[static_cast<std::ptrdiff_t>(x) - stride];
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
}

// Adds to row y the long-range prior towards each chroma bin's mean, the strokes and the model,
// each pulling its pixels towards its auxiliary or target.
[[gnu::always_inline]] inline void add_priors(const IntrinsicEnergy& energy, const IntrinsicEnergy::Auxiliaries& aux,
                                              int y, QuadraticSystem& sys) {
  const IntrinsicOptions& o = energy.options();
  const int w = energy.width();
  const float global = o.w_reg * o.w_global;
  const bool has_model = energy.has_model();
  const std::size_t row = static_cast<std::size_t>(y) * w;
  const std::size_t out = sys.grid.index(0, y);
  const float* __restrict m_in = energy.fit_weight().data() + row;
  float* __restrict alpha = sys.alpha.data() + out;
  float* __restrict gamma = sys.gamma.data() + out;
  float* __restrict b0 = sys.rhs[0].data() + out;
  float* __restrict b1 = sys.rhs[1].data() + out;
  float* __restrict b2 = sys.rhs[2].data() + out;
  float* __restrict b3 = sys.rhs[3].data() + out;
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
}

// Row y's preconditioner: the inverse of each pixel's diagonal block (see QuadraticSystem).
[[gnu::always_inline]] inline void invert_blocks(int y, QuadraticSystem& sys) {
  const int w = sys.grid.width;
  const std::size_t out = sys.grid.index(0, y);
  const float* __restrict alpha = sys.alpha.data() + out;
  const float* __restrict beta = sys.beta.data() + out;
  const float* __restrict mm = sys.m.data() + out;
  const float* __restrict gamma = sys.gamma.data() + out;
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

}  // namespace

void assemble(const IntrinsicEnergy& energy, const LogLayers& current,
              const IntrinsicEnergy::Auxiliaries& aux, QuadraticSystem& sys) {
  const int h = energy.height();
  sys.resize(energy.width(), h);
  // Edge couplings first: the diagonal needs all four edges of a pixel.
  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (auto y = static_cast<int>(y0); y < y1; ++y) assemble_edges(energy, current, y, sys);
  });
  parallel_for(h, [&](std::int64_t y0, std::int64_t y1) {
    for (auto y = static_cast<int>(y0); y < y1; ++y) {
      assemble_fit(energy, y, sys);
      add_priors(energy, aux, y, sys);
      invert_blocks(y, sys);
    }
  });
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
