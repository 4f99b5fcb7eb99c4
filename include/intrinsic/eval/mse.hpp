#pragma once

#include "intrinsic/core/image.hpp"

namespace intrinsic::eval {

// Conventions shared by the image metrics of this module:
// - `truth` and `prediction` have the same width and height and the same channel count, or one
//   of them has 1 channel and is compared against every channel of the other (grey shading
//   against RGB shading).
// - `mask` is empty (every pixel counts) or 1 channel of the same size; pixels where it is
//   > 0 are evaluated.
// - Sums are taken in double precision.
// Mismatched sizes, a mask selecting no pixel and similar misuse throw InvalidArgument.

// Mean squared error over the N evaluated pixels and C channels:
//   MSE = 1/(N·C) Σ_p Σ_c (prediction_pc − truth_pc)².
double mse(const ImageF& truth, const ImageF& prediction, const ImageF& mask = ImageF());

// How scale-invariant metrics fit the unknown global scale of a prediction.
enum class ScaleFit {
  kPerChannel,  // one least-squares scale per channel (Grosse et al. 2009: "each color channel
                // can be rescaled independently")
  kShared,      // one scale for all channels together (the si-MSE of Barron & Malik's MIT code)
};

// Scale-invariant MSE: the MSE after the prediction is multiplied by the scale α that minimises
// it (Grosse et al. 2009, ICCV, Sec. 4). With ScaleFit::kPerChannel,
//   α_c = Σ_p t_pc·x_pc / Σ_p x_pc²   (α_c = 0 when Σ_p x_pc² = 0),
//   si-MSE = 1/(N·C) Σ_p Σ_c (t_pc − α_c·x_pc)²;
// with ScaleFit::kShared the sums of α run over all channels too. t = truth, x = prediction.
double scale_invariant_mse(const ImageF& truth, const ImageF& prediction,
                           const ImageF& mask = ImageF(), ScaleFit fit = ScaleFit::kPerChannel);

}  // namespace intrinsic::eval
