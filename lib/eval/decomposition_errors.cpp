#include "intrinsic/eval/decomposition_errors.hpp"

#include <cstdio>

#include "image_pair.hpp"
#include "intrinsic/eval/mse.hpp"

namespace intrinsic::eval {

DecompositionErrors evaluate_decomposition(const ImageF& truth_albedo, const ImageF& truth_shading,
                                           const ImageF& predicted_albedo, const ImageF& predicted_shading,
                                           const ImageF& mask, const LmseOptions& options) {
  DecompositionErrors errors;
  errors.evaluated_pixels = detail::ImagePair("evaluate_decomposition", truth_albedo, predicted_albedo, mask).selected_count();
  errors.albedo_mse = mse(truth_albedo, predicted_albedo, mask);
  errors.albedo_si_mse = scale_invariant_mse(truth_albedo, predicted_albedo, mask);
  errors.shading_mse = mse(truth_shading, predicted_shading, mask);
  errors.shading_si_mse = scale_invariant_mse(truth_shading, predicted_shading, mask);
  errors.lmse = mit_score(truth_albedo, truth_shading, predicted_albedo, predicted_shading, mask, options);
  return errors;
}

std::string DecompositionErrors::brief() const {
  char text[160];
  std::snprintf(text, sizeof text, "%zu pixels: si-MSE albedo %.5f, shading %.5f; ", evaluated_pixels,
                albedo_si_mse, shading_si_mse);
  return text + lmse.brief();
}

}  // namespace intrinsic::eval
