#pragma once

#include <cstddef>
#include <string>

#include "intrinsic/core/image.hpp"
#include "intrinsic/eval/lmse.hpp"

namespace intrinsic::eval {

// Every image metric of a decomposition against ground truth, as benchmark code reports them.
struct DecompositionErrors {
  std::size_t evaluated_pixels = 0;
  double albedo_mse = 0.0;
  double albedo_si_mse = 0.0;  // ScaleFit::kPerChannel
  double shading_mse = 0.0;
  double shading_si_mse = 0.0;
  MitScore lmse;  // grey and per-channel LMSE of both layers and the MIT scores

  std::string brief() const;
};

// The conventions of mse.hpp apply to each layer (grey shading on either side is compared
// against each channel of the other).
DecompositionErrors evaluate_decomposition(const ImageF& truth_albedo, const ImageF& truth_shading,
                                           const ImageF& predicted_albedo, const ImageF& predicted_shading,
                                           const ImageF& mask = ImageF(), const LmseOptions& options = {});

}  // namespace intrinsic::eval
