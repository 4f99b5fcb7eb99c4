#pragma once

#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/image.hpp"
#include "intrinsic/io/stroke_file.hpp"

namespace intrinsic::strokes {

// What one stroke asks of the decomposition (Meka et al. 2017, section 5).
struct StrokeConstraint {
  io::StrokeType type = io::StrokeType::kConstantShading;
  Eigen::Vector3f color = Eigen::Vector3f::Zero();  // linear RGB target, recolour strokes only
};

// User strokes rasterised into one view: which stroke covers each pixel and how strongly.
// Each pixel belongs to at most one stroke (the strongest). The weight falls off quadratically
// towards the stroke's boundary (eq. 7's w_i(x)).
struct StrokeMap {
  ImageU8 id;      // 0 = no stroke, k = constraints[k - 1]
  ImageF weight;   // in [0, 1]; 0 where id is 0
  std::vector<StrokeConstraint> constraints;

  StrokeMap() = default;
  StrokeMap(int width, int height);

  int width() const { return id.width(); }
  int height() const { return id.height(); }
  bool empty() const { return constraints.empty(); }
  // Pixels with a non-zero weight per stroke (index k - 1).
  std::vector<std::size_t> pixel_counts() const;
};

// The stroke map of the half-size image (dimensions rounded down, as core's downsample): a
// coarse pixel takes the stroke with the largest summed weight among its 2x2 children, with
// the mean of their weights for that stroke.
StrokeMap downsample(const StrokeMap& map);

// The largest number of strokes a map can hold (ids are one byte).
inline constexpr std::size_t kMaxStrokes = 255;

}  // namespace intrinsic::strokes
