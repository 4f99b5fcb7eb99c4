#include "image_pair.hpp"

#include <algorithm>

#include "intrinsic/core/error.hpp"

namespace intrinsic::eval::detail {
namespace {

std::string shape(const ImageF& image) {
  return std::to_string(image.width()) + "x" + std::to_string(image.height()) + "x" +
         std::to_string(image.channels());
}

}  // namespace

ImagePair::ImagePair(const char* metric, const ImageF& truth, const ImageF& prediction,
                     const ImageF& mask)
    : truth_(truth), prediction_(prediction), mask_(mask),
      channels_(std::max(truth.channels(), prediction.channels())) {
  const std::string name(metric);
  require(!truth.empty(), name + ": the truth image is empty");
  require(truth.same_size(prediction), name + ": prediction is " + shape(prediction) +
                                           " but truth is " + shape(truth));
  require(truth.channels() == prediction.channels() || truth.channels() == 1 ||
              prediction.channels() == 1,
          name + ": prediction has " + std::to_string(prediction.channels()) +
              " channels but truth has " + std::to_string(truth.channels()));
  if (!mask.empty()) {
    require(mask.same_size(truth) && mask.channels() == 1,
            name + ": mask is " + shape(mask) + " but must be " + std::to_string(truth.width()) +
                "x" + std::to_string(truth.height()) + "x1");
  }
}

std::size_t ImagePair::selected_count() const {
  if (mask_.empty()) return truth_.pixel_count();
  return static_cast<std::size_t>(
      std::count_if(mask_.values().begin(), mask_.values().end(), [](float m) { return m > 0.0f; }));
}

}  // namespace intrinsic::eval::detail
