#pragma once

#include <string>
#include <vector>

#include "intrinsic/core/image.hpp"

namespace intrinsic::eval {

// The local mean squared error (LMSE) of Grosse, Johnson, Adelson and Freeman, "Ground truth
// dataset and baseline evaluations for intrinsic image algorithms", ICCV 2009, Sec. 4, as
// their evaluation code (intrinsic.py: ssq_error, local_error, score_image) computes it, on one
// channel t (truth) and x (prediction) with mask m:
//   windows w: window × window squares whose top-left corners are (j, i) for
//              i, j = 0, shift, 2·shift, … with the square inside the image (a partial window
//              at the right or bottom edge is not evaluated);
//   α_w   = Σ_w m·t·x / Σ_w m·x²      (α_w = 0 when Σ_w m·x² ≤ min_prediction_energy),
//   SSE_w = Σ_w m·(t − α_w·x)²,
//   LMSE  = Σ_w SSE_w / Σ_w Σ_w m·t².
// The denominator is the error of the all-zero estimate over the same windows, so LMSE lies in
// [0, 1]. (The original code accumulated the denominator once per row of windows instead of per
// window, an indentation slip that later copies fixed; this is the fixed form.)
struct LmseOptions {
  int window = 20;  // side of the square windows in pixels (Grosse et al.: k = 20)
  int shift = 10;   // step between window corners in pixels (Grosse et al.: k / 2)
  // A window whose prediction energy Σ m·x² is at most this gets α = 0, as in the reference
  // code, which works on images scaled to [0, 1].
  double min_prediction_energy = 1e-5;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// LMSE of each channel on its own (the per-channel form of Barron & Malik's MIT evaluation).
// Returns max(truth channels, prediction channels) values. Throws InvalidArgument when the
// image is smaller than one window or the truth is zero in every evaluated window.
std::vector<double> lmse_per_channel(const ImageF& truth, const ImageF& prediction,
                                     const ImageF& mask = ImageF(), const LmseOptions& options = {});

// LMSE of the grey images: truth and prediction are first replaced by the mean of their
// channels (Grosse et al. average the true reflectance over RGB; shading is grey already).
double lmse_grey(const ImageF& truth, const ImageF& prediction, const ImageF& mask = ImageF(),
                 const LmseOptions& options = {});

// The MIT intrinsic images benchmark score of one image.
struct MitScore {
  // Grosse et al.'s score_image: grey LMSE of albedo and shading, and their mean.
  double albedo_lmse = 0.0;
  double shading_lmse = 0.0;
  double lmse = 0.0;  // 0.5·albedo_lmse + 0.5·shading_lmse
  // Barron & Malik's per-channel form: the same per colour channel c (grey shading compared
  // against each channel), and mean_c (0.5·albedo_c + 0.5·shading_c).
  std::vector<double> albedo_lmse_per_channel;
  std::vector<double> shading_lmse_per_channel;
  double lmse_per_channel = 0.0;

  std::string brief() const;
};

// Shading may have 1 or 3 channels on either side; albedo has 1 or 3.
MitScore mit_score(const ImageF& truth_albedo, const ImageF& truth_shading,
                   const ImageF& predicted_albedo, const ImageF& predicted_shading,
                   const ImageF& mask = ImageF(), const LmseOptions& options = {});

}  // namespace intrinsic::eval
