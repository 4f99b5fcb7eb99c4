#pragma once

#include "intrinsic/core/image.hpp"
#include "intrinsic/strokes/stroke_map.hpp"

namespace intrinsic::solver {

// One image to decompose, with what constrains it.
struct IntrinsicProblem {
  ImageF image;  // linear RGB, 3 channels
  // Optional, 1 channel: pixels with mask > 0.5 are solved; the rest keep albedo = image,
  // shading = 1. Empty: every pixel is solved.
  ImageF mask;
  // Optional user strokes rasterised into this view (eq. 7). Empty: none.
  strokes::StrokeMap strokes;
  // Optional stabilisation (eq. 8): the fused log-reflectance of the scene model seen from
  // this view (3 channels) and the per-pixel confidence B(x) in [0, 1] (1 channel, 0 where the
  // model has nothing or the pixel is foreground). Both empty: no stabilisation. When given,
  // the model also initialises the reflectance where B > 0.
  ImageF reflectance_model;
  ImageF model_confidence;

  // Throws InvalidArgument naming the input whose size or channel count is wrong.
  void validate() const;
  int width() const { return image.width(); }
  int height() const { return image.height(); }
};

}  // namespace intrinsic::solver
