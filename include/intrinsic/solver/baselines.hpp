#pragma once

#include "intrinsic/solver/intrinsic_problem.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"

namespace intrinsic::solver {

// Baselines for comparison (not defaults). Both ignore strokes and the reflectance model, and
// return the solver's result type: grey shading, albedo = image / shading, and unsolved pixels
// as albedo = image, shading = 1. Albedo is normalised as IntrinsicOptions::normalize_percentile
// describes (color_retinex), or by its maximum (constant_shading).

// Everything is reflectance: the shading is one constant, so the albedo is the image scaled to
// put the largest channel of its brightest solved pixel at 1.
IntrinsicResult constant_shading(const IntrinsicProblem& problem);

// Color Retinex as evaluated by Grosse et al. 2009 (ICCV, "Ground truth dataset and baseline
// evaluations for intrinsic image algorithms"): a gradient of the log image between 4-neighbours
// belongs to reflectance when the chromatic part of the log-RGB gradient (its deviation from the
// channel mean) has norm above `threshold_color`, or the grey part (the channel mean) exceeds
// `threshold_gray` in magnitude. Log reflectance is the least-squares reintegration (Poisson) of
// the reflectance gradients of the log grey image (mean of RGB), over the solved pixels; shading
// is grey image / reflectance.
// The default thresholds are the best of Grosse et al.'s grid (logspace(-1.5, 0, 5) for each) on
// the training split of bench/RESULTS.md.
struct RetinexOptions {
  float threshold_gray = 1.0f;
  float threshold_color = 0.075f;
  // Values are clipped from below at this fraction of the image's maximum before the log
  // (Grosse et al. clip at 3 of 255).
  float floor = 3.0f / 255.0f;
  float normalize_percentile = 0.99f;

  void validate() const;  // throws InvalidArgument naming the bad field
};

IntrinsicResult color_retinex(const IntrinsicProblem& problem, const RetinexOptions& options = {});

}  // namespace intrinsic::solver
