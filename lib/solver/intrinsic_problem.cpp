#include "intrinsic/solver/intrinsic_problem.hpp"

#include "intrinsic/core/error.hpp"

namespace intrinsic::solver {

void IntrinsicProblem::validate() const {
  require(!image.empty() && image.channels() == 3, "IntrinsicProblem.image must be a non-empty 3-channel image");
  const auto same_size = [&](const auto& other) { return other.same_size(image); };
  require(mask.empty() || (same_size(mask) && mask.channels() == 1),
          "IntrinsicProblem.mask must be empty or a 1-channel image of the input's size");
  require(strokes.empty() || (strokes.width() == width() && strokes.height() == height()),
          "IntrinsicProblem.strokes must be empty or rasterised at the input's size");
  require(reflectance_model.empty() == model_confidence.empty(),
          "IntrinsicProblem.reflectance_model and model_confidence must be given together");
  require(reflectance_model.empty() || (same_size(reflectance_model) && reflectance_model.channels() == 3),
          "IntrinsicProblem.reflectance_model must be a 3-channel image of the input's size");
  require(model_confidence.empty() || (same_size(model_confidence) && model_confidence.channels() == 1),
          "IntrinsicProblem.model_confidence must be a 1-channel image of the input's size");
}

}  // namespace intrinsic::solver
