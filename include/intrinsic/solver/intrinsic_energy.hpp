#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/solver/intrinsic_options.hpp"
#include "intrinsic/solver/intrinsic_problem.hpp"
#include "intrinsic/solver/log_layers.hpp"
#include "intrinsic/strokes/stroke_map.hpp"

namespace intrinsic::solver {

// The values of the energy's terms for one (r, s), unweighted, and the weighted total
// E = E_fit + w_r (w_p E_p + w_g E_g + w_m E_m + w_c E_c) + w_u E_user + w_s E_stab (eq. 3, 5).
struct EnergyTerms {
  double fit = 0.0;       // eq. 4
  double sparsity = 0.0;  // eq. 6 (smoothed; 0 when neighbours are equal)
  double global = 0.0;    // long-range chroma prior
  double shading = 0.0;   // shading smoothness
  double chroma = 0.0;    // reflectance chroma
  double user = 0.0;      // eq. 7, auxiliaries at their optimum
  double stab = 0.0;      // eq. 8
  double total = 0.0;

  std::string to_string() const;
};

// A stroke in the solver's terms: what it constrains and, for recolour strokes, the target
// log-reflectance.
struct StrokeTerm {
  io::StrokeType type = io::StrokeType::kConstantShading;
  Eigen::Vector3f log_color = Eigen::Vector3f::Zero();
};

// The coefficients of the energy on one pixel grid, derived once from the problem. Edge arrays
// hold the edge from pixel k to its right (x+1) or lower (y+1) neighbour; edges leaving the grid
// or touching an unsolved pixel have weight 0.
class IntrinsicEnergy {
 public:
  IntrinsicEnergy() = default;
  IntrinsicEnergy(const IntrinsicProblem& problem, const IntrinsicOptions& options);
  // Rebuilds the coefficients for another problem, reusing this object's storage.
  void reset(const IntrinsicProblem& problem, const IntrinsicOptions& options);

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t size() const { return fit_weight_.size(); }
  const IntrinsicOptions& options() const { return options_; }

  // Every term at (r, s); the auxiliaries (stroke means, chroma-bin means) are taken at their
  // closed-form optimum for this (r, s), so the energy is a function of (r, s) alone.
  EnergyTerms evaluate(const LogLayers& layers) const;

  // The closed-form auxiliaries for (r, s): per stroke, the weighted mean of s (shading strokes)
  // or r (reflectance strokes) over its pixels; recolour strokes' targets are fixed. Per
  // chroma bin, the weighted mean of r.
  struct Auxiliaries {
    std::vector<Eigen::Vector4f> stroke;  // (r0, r1, r2, s); unused parts are 0
    std::vector<Eigen::Vector3f> bin;
  };
  Auxiliaries optimal_auxiliaries(const LogLayers& layers) const;
  // The same into `out`, reusing its storage.
  void optimal_auxiliaries(const LogLayers& layers, Auxiliaries& out) const;
  // The energy with the given auxiliaries held fixed (what each flip-flop step minimises).
  EnergyTerms evaluate(const LogLayers& layers, const Auxiliaries& auxiliaries) const;

  // The input image's log, per channel plane.
  const std::array<std::vector<float>, 3>& log_image() const { return log_image_; }
  const std::vector<float>& fit_weight() const { return fit_weight_; }
  const std::vector<float>& chroma_weight_right() const { return chroma_right_; }
  const std::vector<float>& chroma_weight_down() const { return chroma_down_; }
  const std::vector<float>& shading_weight_right() const { return shading_right_; }
  const std::vector<float>& shading_weight_down() const { return shading_down_; }
  const std::vector<std::int32_t>& chroma_bin() const { return chroma_bin_; }  // -1: none
  std::size_t bin_count() const { return bin_count_; }
  const std::vector<std::uint8_t>& stroke_id() const { return stroke_id_; }  // 0: none
  const std::vector<float>& stroke_weight() const { return stroke_weight_; }
  const std::vector<StrokeTerm>& strokes() const { return strokes_; }
  const std::array<std::vector<float>, 3>& model() const { return model_; }
  const std::vector<float>& model_confidence() const { return confidence_; }  // empty: none
  const std::vector<std::uint8_t>& solved() const { return solved_; }
  // Input pixels with a NaN or infinite channel, read as black (unreliable: the priors fill them).
  std::int64_t non_finite_pixels() const { return non_finite_pixels_; }
  bool has_model() const { return !confidence_.empty(); }
  // Whether the energy is invariant under (r + c, s - c): no recolour stroke, no model.
  bool scale_is_free() const;

  // The smoothed p-norm of eq. 6 for a squared difference t, minus its value at t = 0.
  float sparsity_cost(float t) const;
  // d sparsity_cost / dt: the IRLS weight of an edge whose squared difference is t (computed
  // with a polynomial power function, relative error below 1e-5).
  float sparsity_weight(float t) const;

 private:
  int width_ = 0;
  int height_ = 0;
  IntrinsicOptions options_;
  std::array<std::vector<float>, 3> log_image_;
  std::vector<Eigen::Vector3f> chroma_;
  std::vector<std::int32_t> bin_of_cell_;
  std::vector<float> fit_weight_;
  std::vector<std::uint8_t> solved_;
  std::int64_t non_finite_pixels_ = 0;
  std::vector<float> chroma_right_, chroma_down_;
  std::vector<float> shading_right_, shading_down_;
  std::vector<std::int32_t> chroma_bin_;
  std::size_t bin_count_ = 0;
  float sparsity_offset_ = 0.0f;  // (delta^2)^(p/2), so that a zero difference costs nothing
  std::vector<std::uint8_t> stroke_id_;
  std::vector<float> stroke_weight_;
  std::vector<StrokeTerm> strokes_;
  std::array<std::vector<float>, 3> model_;
  std::vector<float> confidence_;
};

}  // namespace intrinsic::solver
