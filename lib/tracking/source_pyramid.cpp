#include "source_pyramid.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::tracking::detail {
namespace {

constexpr float kSameSurface = 0.03f;  // relative depth difference within a 2x2 block
constexpr float kDepthJump = 0.05f;    // relative depth difference across a normal's stencil
constexpr int kNormalLevel = 2;        // quarter resolution

void reshape(ImageF& image, int width, int height, int channels) {
  if (!image.same_size(width, height) || image.channels() != channels) image = ImageF(width, height, channels);
}

void clip(const ImageF& depth, float depth_min, float depth_max, ImageF& out) {
  reshape(out, depth.width(), depth.height(), 1);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const float d = depth.data()[i];
    out.data()[i] = d >= depth_min && d <= depth_max ? d : 0.0f;
  }
}

void downsample(const ImageF& depth, ImageF& out) {
  const int w = depth.width() / 2, h = depth.height() / 2;
  reshape(out, w, h, 1);
  parallel_for(h, [&](std::int64_t first, std::int64_t last) {
    for (auto y = static_cast<int>(first); y < last; ++y)
      for (int x = 0; x < w; ++x) {
        const float s[4] = {depth(2 * x, 2 * y), depth(2 * x + 1, 2 * y), depth(2 * x, 2 * y + 1),
                            depth(2 * x + 1, 2 * y + 1)};
        float nearest = 0.0f;
        for (const float d : s)
          if (d > 0.0f && (nearest == 0.0f || d < nearest)) nearest = d;
        float sum = 0.0f;
        int count = 0;
        for (const float d : s)
          if (d > 0.0f && d - nearest <= kSameSurface * nearest) {
            sum += d;
            ++count;
          }
        out(x, y) = count > 0 ? sum / static_cast<float>(count) : 0.0f;
      }
  });
}

// Normals from central differences of back-projected neighbours; none across depth jumps or
// next to invalid pixels (left zero).
void estimate_normals(const ImageF& depth, const PinholeCamera& camera, ImageF& normals) {
  const int w = depth.width(), h = depth.height();
  reshape(normals, w, h, 3);
  normals.fill(0.0f);
  auto point = [&](int x, int y) { return camera.unproject(static_cast<float>(x), static_cast<float>(y), depth(x, y)); };
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const float d = depth(x, y);
      if (d <= 0.0f) continue;
      const float around[4] = {depth(x - 1, y), depth(x + 1, y), depth(x, y - 1), depth(x, y + 1)};
      bool smooth = true;
      for (const float n : around) smooth = smooth && n > 0.0f && std::abs(n - d) <= kDepthJump * d;
      if (!smooth) continue;
      Eigen::Vector3f n = (point(x + 1, y) - point(x - 1, y)).cross(point(x, y + 1) - point(x, y - 1));
      const float norm = n.norm();
      if (!(norm > 0.0f)) continue;
      n /= norm;
      if (n.dot(point(x, y)) > 0.0f) n = -n;  // face the camera
      Eigen::Map<Eigen::Vector3f>(normals.pixel(x, y)) = n;
    }
}

}  // namespace

void SourcePyramid::build(const ImageF& depth, const PinholeCamera& camera, int levels, float depth_min,
                          float depth_max) {
  require(levels >= 1, "SourcePyramid: levels must be >= 1");
  // Enough levels for the normals, even when ICP runs on fewer; stop before images get tiny.
  const int wanted = std::max(levels, kNormalLevel + 1);
  depth_.resize(static_cast<std::size_t>(wanted));
  camera_.resize(static_cast<std::size_t>(wanted));
  clip(depth, depth_min, depth_max, depth_[0]);
  camera_[0] = camera;
  int built = 1;
  for (; built < wanted; ++built) {
    const ImageF& finer = depth_[static_cast<std::size_t>(built - 1)];
    if (finer.width() < 16 || finer.height() < 16) break;
    downsample(finer, depth_[static_cast<std::size_t>(built)]);
    camera_[static_cast<std::size_t>(built)] = camera_[static_cast<std::size_t>(built - 1)].downsampled();
  }
  levels_ = std::min(levels, built);
  normal_level_ = std::min(kNormalLevel, built - 1);
  estimate_normals(depth_[static_cast<std::size_t>(normal_level_)], camera_[static_cast<std::size_t>(normal_level_)],
                   normals_);
}

}  // namespace intrinsic::tracking::detail
