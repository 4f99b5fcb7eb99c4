#pragma once

#include <string>

namespace intrinsic::solver {

// How the stroke auxiliaries s_i, r_i of eq. 7 are updated.
enum class AuxiliaryUpdate {
  // Section 6.2's flip-flop: before each IRLS step the auxiliaries are set in closed form to
  // the weighted means of their strokes' pixels, then held fixed while the pixels are solved.
  kFlipFlop,
  // As kFlipFlop, and after each IRLS step every stroke's pixels move by the exact minimiser of
  // the surrogate over uniform shifts of r0, r1, r2 and s on the stroke, the auxiliary
  // following (a coarse correction per stroke). The flip-flop alone lets a stroke as a whole
  // move only slowly under w_u = 1000 (docs/design-notes.md).
  kFlipFlopWithStrokeCorrection,
};

// The energy of Meka et al. 2017, eq. 3–8, and the schedule of its solver (section 6.2).
// Defaults are the paper's values where it gives them (w_r, w_u, w_s, 5 levels, 7 IRLS x 7 PCG,
// chroma sharpness 15); the regulariser weights come from the tuning in bench/RESULTS.md.
struct IntrinsicOptions {
  // Energy weights (eq. 3 and 5).
  float w_reg = 1.0f;           // w_r
  float w_user = 1000.0f;       // w_u
  float w_stab = 10.0f;         // w_s
  float w_sparsity = 1.0f;      // w_p: reflectance sparsity, eq. 6
  float w_global = 0.05f;       // w_g: long-range chroma prior
  float w_shading = 1.0f;       // w_m: shading smoothness across chroma edges
  float w_chroma = 1.0f;        // w_c: reflectance chroma close to the input's

  // Sparsity norm: sum of omega_cs * (|r(x) - r(y)|^2 + delta^2)^(p/2) (eq. 6 smoothed).
  float p = 0.8f;
  float delta = 0.2f;
  float chroma_sharpness = 15.0f;  // omega_cs = exp(-chroma_sharpness * |c(x) - c(y)|)
  // Shading smoothness weight per edge: (1 - omega_cs) + shading_floor.
  float shading_floor = 3.0f;
  // Long-range prior: pixels are grouped by chromaticity in square bins of this side (in the
  // (r, g) chromaticity plane); each pixel is tied to its bin's mean reflectance, which equals
  // tying every pair of pixels of the bin.
  float chroma_bin_size = 0.02f;

  // Pixels the fit term trusts less: any channel at or above `saturation` (clipped), or
  // luminance below `dark` (noise dominated). Their fit weight is `unreliable_fit_weight`.
  float saturation = 0.99f;
  float dark = 0.002f;
  float unreliable_fit_weight = 0.05f;

  // Solver schedule.
  int levels = 5;
  int irls_iterations = 7;
  int pcg_iterations = 7;
  int min_level_side = 3;       // no pyramid level smaller than this
  int tile_size = 32;           // side of the Schwarz sub-domains (pixels)
  AuxiliaryUpdate auxiliary_update = AuxiliaryUpdate::kFlipFlopWithStrokeCorrection;
  // Also evaluate the energy before and after every level (two evaluations per level) for the
  // summary; otherwise only the finest level's initial and final energies are evaluated.
  bool trace_energy = false;

  // When neither recolour strokes nor a reflectance model fix the global scale, shift the
  // solution (r + c, s - c) so that this percentile of the per-pixel maximum albedo channel
  // over solved pixels is 1.
  float normalize_percentile = 0.99f;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
  // "w_p=1 w_g=0.05 ..." for metadata and reports.
  std::string to_string() const;
};

}  // namespace intrinsic::solver
