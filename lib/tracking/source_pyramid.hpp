#pragma once

#include <algorithm>
#include <vector>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"

namespace intrinsic::tracking::detail {

// The source side of ICP for one depth map: a depth pyramid, finest level first, and normals
// for the correspondence test. Buffers are kept between frames of the same size.
class SourcePyramid {
 public:
  // Depth outside [depth_min, depth_max] is dropped. Each coarser level holds, per pixel, the
  // mean of the valid samples of its 2x2 block within 3% of the nearest one's depth (a depth
  // edge keeps the front surface).
  void build(const ImageF& depth, const PinholeCamera& camera, int levels, float depth_min, float depth_max);

  int levels() const { return levels_; }
  const ImageF& depth(int level) const { return depth_[static_cast<std::size_t>(level)]; }
  const PinholeCamera& camera(int level) const { return camera_[static_cast<std::size_t>(level)]; }

  // The camera-frame normal (facing the camera) for pixel (x, y) of `level`, or null. Normals
  // are estimated once at quarter resolution, by central differences of the 4x4-pixel means,
  // where the sensor's depth noise and quantisation no longer swamp them (at full resolution a
  // Kinect's depth steps turn most normals by more than the 14-degree test allows); finer
  // levels look theirs up there.
  const float* normal(int level, int x, int y) const {
    const int shift = normal_level_ - level;
    const float* n = normals_.pixel(std::min(x >> shift, normals_.width() - 1), std::min(y >> shift, normals_.height() - 1));
    return n[2] != 0.0f ? n : nullptr;
  }

 private:
  int levels_ = 0;
  int normal_level_ = 0;
  std::vector<ImageF> depth_;
  std::vector<PinholeCamera> camera_;
  ImageF normals_;
};

}  // namespace intrinsic::tracking::detail
