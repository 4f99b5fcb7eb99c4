#include "intrinsic/solver/intrinsic_energy.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "intrinsic/core/color.hpp"
#include "fast_math.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::solver {
namespace {

using Vec4d = Eigen::Vector4d;

// Squared norm of the chroma part (component orthogonal to (1, 1, 1)) of a 3-vector.
inline float chroma_norm2(float a, float b, float c) {
  const float mean = (a + b + c) * (1.0f / 3.0f);
  return (a - mean) * (a - mean) + (b - mean) * (b - mean) + (c - mean) * (c - mean);
}

}  // namespace

std::string EnergyTerms::to_string() const {
  std::ostringstream out;
  out << "total=" << total << " fit=" << fit << " sparsity=" << sparsity << " global=" << global
      << " shading=" << shading << " chroma=" << chroma << " user=" << user << " stab=" << stab;
  return out.str();
}

IntrinsicEnergy::IntrinsicEnergy(const IntrinsicProblem& problem, const IntrinsicOptions& options) {
  reset(problem, options);
}

void IntrinsicEnergy::reset(const IntrinsicProblem& problem, const IntrinsicOptions& options) {
  problem.validate();
  options.validate();
  width_ = problem.width();
  height_ = problem.height();
  options_ = options;
  sparsity_offset_ = detail::fast_pow(options.delta * options.delta, 0.5f * options.p);
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  const ImageF& image = problem.image;

  solved_.assign(n, 1);
  if (!problem.mask.empty())
    for (std::size_t k = 0; k < n; ++k) solved_[k] = problem.mask.data()[k] > 0.5f ? 1 : 0;

  for (auto& plane : log_image_) plane.resize(n);
  fit_weight_.resize(n);
  std::vector<Eigen::Vector3f>& chroma = chroma_;
  chroma.resize(n);
  non_finite_pixels_ = parallel_reduce(
      static_cast<std::int64_t>(n), std::int64_t{0},
      [&](std::int64_t k0, std::int64_t k1) {
        std::int64_t non_finite = 0;
        for (auto k = static_cast<std::size_t>(k0); k < static_cast<std::size_t>(k1); ++k) {
          Eigen::Vector3f rgb(image.data()[3 * k], image.data()[3 * k + 1], image.data()[3 * k + 2]);
          // A pixel with a non-finite channel is read as black, so also its chromaticity and the
          // edge weights it enters (an infinite one made them huge: the solve ended far above its
          // initial energy).
          if (!rgb.allFinite()) {
            rgb.setZero();
            non_finite += solved_[k];
          }
          for (int c = 0; c < 3; ++c) log_image_[c][k] = safe_log(rgb[c]);
          chroma[k] = chromaticity(rgb);
          const bool unreliable = rgb.maxCoeff() >= options.saturation || luminance(rgb) < options.dark;
          fit_weight_[k] = solved_[k] ? (unreliable ? options.unreliable_fit_weight : 1.0f) : 0.0f;
        }
        return non_finite;
      },
      std::plus<>());

  // Edge weights: omega_cs of eq. 6 and the shading smoothness weight.
  chroma_right_.assign(n, 0.0f);
  chroma_down_.assign(n, 0.0f);
  shading_right_.assign(n, 0.0f);
  shading_down_.assign(n, 0.0f);
  auto set_edge = [&](std::size_t a, std::size_t b, float& chroma_w, float& shading_w) {
    if (!solved_[a] || !solved_[b]) return;
    const float omega = std::exp(-options.chroma_sharpness * (chroma[a] - chroma[b]).norm());
    chroma_w = omega;
    shading_w = (1.0f - omega) + options.shading_floor;
  };
  parallel_for(height_, [&](std::int64_t y0, std::int64_t y1) {
    for (auto y = static_cast<int>(y0); y < static_cast<int>(y1); ++y)
      for (int x = 0; x < width_; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * width_ + x;
        if (x + 1 < width_) set_edge(k, k + 1, chroma_right_[k], shading_right_[k]);
        if (y + 1 < height_) set_edge(k, k + width_, chroma_down_[k], shading_down_[k]);
      }
  });

  // Chroma bins of the long-range prior over the (r, g) chromaticity square, numbered in order
  // of first appearance.
  chroma_bin_.assign(n, -1);
  const auto side = static_cast<std::size_t>(std::ceil(1.0f / options.chroma_bin_size)) + 1;
  std::vector<std::int32_t>& bin_of_cell = bin_of_cell_;
  bin_of_cell.assign(side * side, -1);
  bin_count_ = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (fit_weight_[k] <= 0.0f) continue;
    const auto bx = std::min(side - 1, static_cast<std::size_t>(chroma[k].x() / options.chroma_bin_size));
    const auto by = std::min(side - 1, static_cast<std::size_t>(chroma[k].y() / options.chroma_bin_size));
    std::int32_t& bin = bin_of_cell[bx * side + by];
    if (bin < 0) bin = static_cast<std::int32_t>(bin_count_++);
    chroma_bin_[k] = bin;
  }

  // Strokes.
  strokes_.clear();
  stroke_id_.assign(n, 0);
  stroke_weight_.assign(n, 0.0f);
  if (!problem.strokes.empty()) {
    for (const strokes::StrokeConstraint& c : problem.strokes.constraints) {
      StrokeTerm term;
      term.type = c.type;
      for (int ch = 0; ch < 3; ++ch) term.log_color[ch] = safe_log(c.color[ch]);
      strokes_.push_back(term);
    }
    for (std::size_t k = 0; k < n; ++k)
      if (solved_[k] && problem.strokes.id.data()[k] > 0 && problem.strokes.weight.data()[k] > 0.0f) {
        stroke_id_[k] = problem.strokes.id.data()[k];
        stroke_weight_[k] = problem.strokes.weight.data()[k];
      }
  }

  // Stabilisation model (eq. 8).
  confidence_.clear();
  if (!problem.model_confidence.empty()) {
    confidence_.resize(n);
    for (auto& plane : model_) plane.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const float b = problem.model_confidence.data()[k];
      confidence_[k] = solved_[k] && std::isfinite(b) ? std::clamp(b, 0.0f, 1.0f) : 0.0f;
      for (int c = 0; c < 3; ++c) {
        const float m = problem.reflectance_model.data()[3 * k + c];
        model_[c][k] = std::isfinite(m) ? m : 0.0f;
        if (!std::isfinite(m)) confidence_[k] = 0.0f;
      }
    }
  }
}

bool IntrinsicEnergy::scale_is_free() const {
  if (has_model()) return false;
  return std::none_of(strokes_.begin(), strokes_.end(),
                      [](const StrokeTerm& t) { return t.type == io::StrokeType::kRecolor; });
}

float IntrinsicEnergy::sparsity_cost(float t) const {
  // fast_pow is within 2e-6 relative of std::pow here and several times cheaper; this cost is
  // summed over every edge for each reported energy.
  return detail::fast_pow(t + options_.delta * options_.delta, 0.5f * options_.p) - sparsity_offset_;
}

float IntrinsicEnergy::sparsity_weight(float t) const {
  return detail::irls_weight(t, options_.p, options_.delta * options_.delta);
}

IntrinsicEnergy::Auxiliaries IntrinsicEnergy::optimal_auxiliaries(const LogLayers& layers) const {
  Auxiliaries aux;
  optimal_auxiliaries(layers, aux);
  return aux;
}

void IntrinsicEnergy::optimal_auxiliaries(const LogLayers& layers, Auxiliaries& aux) const {
  const std::size_t n = size();
  // Weighted sums in double, (sum w r0, sum w r1, sum w r2, sum w s) and sum w per stroke in
  // slot 3 of an extra entry; (sum m r0, sum m r1, sum m r2, sum m) per bin. Summed per chunk
  // of pixels (a fixed count, so the result does not depend on the thread count), then in
  // chunk order; kept per calling thread so that repeated calls do not allocate.
  constexpr std::int64_t kChunks = 8;
  const std::size_t strokes = strokes_.size(), entries = 2 * strokes + bin_count_;
  thread_local std::vector<Vec4d> caller_partial;
  std::vector<Vec4d>& partial = caller_partial;  // the caller's, also inside the workers
  partial.assign(static_cast<std::size_t>(kChunks) * entries, Vec4d::Zero());
  const std::int64_t chunk = (static_cast<std::int64_t>(n) + kChunks - 1) / kChunks;
  parallel_for(
      kChunks,
      [&](std::int64_t c0, std::int64_t c1) {
        for (std::int64_t c = c0; c < c1; ++c) {
          Vec4d* sums = partial.data() + static_cast<std::size_t>(c) * entries;
          const auto end = static_cast<std::size_t>(std::min<std::int64_t>(static_cast<std::int64_t>(n), (c + 1) * chunk));
          for (auto k = static_cast<std::size_t>(c * chunk); k < end; ++k) {
            const Vec4d value(layers.r[0][k], layers.r[1][k], layers.r[2][k], layers.s[k]);
            if (stroke_id_[k] > 0) {
              sums[stroke_id_[k] - 1] += stroke_weight_[k] * value;
              sums[strokes + stroke_id_[k] - 1][3] += stroke_weight_[k];
            }
            if (chroma_bin_[k] >= 0) {
              Vec4d& bin = sums[2 * strokes + static_cast<std::size_t>(chroma_bin_[k])];
              bin.head<3>() += fit_weight_[k] * value.head<3>();
              bin[3] += fit_weight_[k];
            }
          }
        }
      },
      1);
  for (std::int64_t c = 1; c < kChunks; ++c)
    for (std::size_t e = 0; e < entries; ++e) partial[e] += partial[static_cast<std::size_t>(c) * entries + e];
  const Vec4d* stroke_sum = partial.data();
  const Vec4d* stroke_weight = partial.data() + strokes;
  const Vec4d* bin_sum = partial.data() + 2 * strokes;
  aux.stroke.assign(strokes_.size(), Eigen::Vector4f::Zero());
  for (std::size_t i = 0; i < strokes_.size(); ++i) {
    if (strokes_[i].type == io::StrokeType::kRecolor) {
      aux.stroke[i].head<3>() = strokes_[i].log_color;
    } else if (stroke_weight[i][3] > 0.0) {
      aux.stroke[i] = (stroke_sum[i] / stroke_weight[i][3]).cast<float>();
    }
  }
  aux.bin.assign(bin_count_, Eigen::Vector3f::Zero());
  for (std::size_t b = 0; b < bin_count_; ++b)
    if (bin_sum[b][3] > 0.0) aux.bin[b] = (bin_sum[b].head<3>() / bin_sum[b][3]).cast<float>();
}

EnergyTerms IntrinsicEnergy::evaluate(const LogLayers& layers) const {
  return evaluate(layers, optimal_auxiliaries(layers));
}

EnergyTerms IntrinsicEnergy::evaluate(const LogLayers& layers, const Auxiliaries& aux) const {
  require(layers.width == width_ && layers.height == height_, "IntrinsicEnergy::evaluate: layer size mismatch");
  const auto& r = layers.r;
  const auto& s = layers.s;
  using Terms = std::array<double, 7>;
  const Terms sums = parallel_reduce(
      height_, Terms{},
      [&](std::int64_t y0, std::int64_t y1) {
        Terms t{};
        for (std::int64_t y = y0; y < y1; ++y)
          for (int x = 0; x < width_; ++x) {
            const std::size_t k = static_cast<std::size_t>(y) * width_ + x;
            if (!solved_[k]) continue;
            const float m = fit_weight_[k];
            float fit = 0.0f;
            for (int c = 0; c < 3; ++c) {
              const float e = log_image_[c][k] - r[c][k] - s[k];
              fit += e * e;
            }
            t[0] += m * fit;
            auto edge = [&](std::size_t j, float chroma_w, float shading_w) {
              if (chroma_w > 0.0f) {
                float d2 = 0.0f;
                for (int c = 0; c < 3; ++c) d2 += (r[c][k] - r[c][j]) * (r[c][k] - r[c][j]);
                t[1] += chroma_w * sparsity_cost(d2);
              }
              if (shading_w > 0.0f) t[3] += shading_w * (s[k] - s[j]) * (s[k] - s[j]);
            };
            if (x + 1 < width_) edge(k + 1, chroma_right_[k], shading_right_[k]);
            if (y + 1 < height_) edge(k + width_, chroma_down_[k], shading_down_[k]);
            if (chroma_bin_[k] >= 0) {
              const Eigen::Vector3f& mu = aux.bin[chroma_bin_[k]];
              float d2 = 0.0f;
              for (int c = 0; c < 3; ++c) d2 += (r[c][k] - mu[c]) * (r[c][k] - mu[c]);
              t[2] += m * d2;
            }
            t[4] += m * chroma_norm2(r[0][k] - log_image_[0][k], r[1][k] - log_image_[1][k],
                                     r[2][k] - log_image_[2][k]);
            if (stroke_id_[k] > 0) {
              const StrokeTerm& term = strokes_[stroke_id_[k] - 1];
              const Eigen::Vector4f& a = aux.stroke[stroke_id_[k] - 1];
              float d2 = 0.0f;
              if (term.type == io::StrokeType::kConstantShading) {
                d2 = (s[k] - a[3]) * (s[k] - a[3]);
              } else {
                for (int c = 0; c < 3; ++c) d2 += (r[c][k] - a[c]) * (r[c][k] - a[c]);
              }
              t[5] += stroke_weight_[k] * d2;
            }
            if (has_model() && confidence_[k] > 0.0f) {
              float d2 = 0.0f;
              for (int c = 0; c < 3; ++c) d2 += (r[c][k] - model_[c][k]) * (r[c][k] - model_[c][k]);
              t[6] += confidence_[k] * d2;
            }
          }
        return t;
      },
      [](Terms a, const Terms& b) {
        for (std::size_t i = 0; i < a.size(); ++i) a[i] += b[i];
        return a;
      },
      8);
  const IntrinsicOptions& o = options_;
  EnergyTerms e;
  e.fit = sums[0];
  e.sparsity = sums[1];
  e.global = sums[2];
  e.shading = sums[3];
  e.chroma = sums[4];
  e.user = sums[5];
  e.stab = sums[6];
  e.total = e.fit +
            o.w_reg * (o.w_sparsity * e.sparsity + o.w_global * e.global + o.w_shading * e.shading +
                       o.w_chroma * e.chroma) +
            o.w_user * e.user + o.w_stab * e.stab;
  return e;
}

}  // namespace intrinsic::solver
