#pragma once

#include <cstddef>
#include <string>

#include "intrinsic/core/image.hpp"

namespace intrinsic::eval::detail {

// A truth/prediction pair under the module's conventions (see mse.hpp): equal sizes, equal
// channel counts or one side with 1 channel broadcast to the other's, an optional mask.
class ImagePair {
 public:
  // Throws InvalidArgument, prefixed with `metric`, when the shapes do not fit.
  ImagePair(const char* metric, const ImageF& truth, const ImageF& prediction, const ImageF& mask);

  int width() const { return truth_.width(); }
  int height() const { return truth_.height(); }
  int channels() const { return channels_; }
  bool selected(int x, int y) const { return mask_.empty() || mask_(x, y) > 0.0f; }
  double truth(int x, int y, int c) const { return value(truth_, x, y, c); }
  double prediction(int x, int y, int c) const { return value(prediction_, x, y, c); }
  // The number of selected pixels.
  std::size_t selected_count() const;

 private:
  static double value(const ImageF& image, int x, int y, int c) {
    return image(x, y, image.channels() == 1 ? 0 : c);
  }

  const ImageF& truth_;
  const ImageF& prediction_;
  const ImageF& mask_;
  int channels_;
};

}  // namespace intrinsic::eval::detail
