#include "intrinsic/synth/depth_noise.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/synth/random.hpp"

namespace intrinsic::synth {
namespace {

// Streams of per-pixel random numbers.
enum Stream : std::uint64_t { kNoiseU1 = 1, kNoiseU2, kEdgeDrop, kDropout, kHoles };

double pixel_uniform(std::uint64_t seed, std::uint64_t frame, Stream stream, std::size_t pixel) {
  return to_unit(hash64(seed, frame, stream, pixel));
}

void check(bool ok, const char* field, const std::string& why) {
  if (!ok) throw InvalidArgument(std::string("DepthNoiseOptions.") + field + " is invalid: " + why);
}

}  // namespace

void DepthNoiseOptions::validate() const {
  check(sigma_a >= 0.0, "sigma_a", "must be >= 0");
  check(sigma_b >= 0.0, "sigma_b", "must be >= 0");
  check(baseline > 0.0, "baseline", "must be > 0");
  check(subpixel > 0.0, "subpixel", "must be > 0");
  check(z_min >= 0.0 && z_max > z_min, "z_max", "must exceed z_min >= 0");
  check(edge_relative > 0.0, "edge_relative", "must be > 0");
  check(edge_drop_probability >= 0.0 && edge_drop_probability <= 1.0, "edge_drop_probability", "must lie in [0, 1]");
  check(dropout_probability >= 0.0 && dropout_probability <= 1.0, "dropout_probability", "must lie in [0, 1]");
  check(min_holes >= 0 && max_holes >= min_holes, "max_holes", "must be >= min_holes >= 0");
  check(min_hole_radius > 0.0 && max_hole_radius >= min_hole_radius, "max_hole_radius", "must be >= min_hole_radius > 0");
}

ImageF add_depth_noise(const ImageF& depth, const PinholeCamera& camera, const DepthNoiseOptions& options,
                       std::uint64_t seed, std::uint64_t frame) {
  options.validate();
  require(depth.channels() == 1, "add_depth_noise: depth must have 1 channel");
  require(depth.same_size(camera.width, camera.height), "add_depth_noise: depth and camera sizes differ");
  const int w = depth.width(), h = depth.height();
  auto jump = [&](float a, float b) {
    if ((a > 0.0f) != (b > 0.0f)) return true;
    return a > 0.0f && std::abs(a - b) > options.edge_relative * std::min(a, b);
  };
  const double disparity_scale = static_cast<double>(camera.fx) * options.baseline;

  ImageF out(w, h, 1);
  parallel_for(h, [&](std::int64_t first, std::int64_t last) {
    for (int y = static_cast<int>(first); y < static_cast<int>(last); ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t pixel = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
        const double z = depth(x, y);
        if (z <= 0.0) continue;
        // Whether a pixel of the 3x3 neighbourhood ends a depth jump to one of its 4-neighbours
        // (the clean depth decides where edges are).
        bool near_edge = false;
        for (int dy = -1; dy <= 1 && !near_edge; ++dy)
          for (int dx = -1; dx <= 1 && !near_edge; ++dx) {
            const int qx = x + dx, qy = y + dy;
            if (!depth.contains(qx, qy)) continue;
            for (const auto& [ox, oy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}})
              if (depth.contains(qx + ox, qy + oy) && jump(depth(qx, qy), depth(qx + ox, qy + oy))) near_edge = true;
          }
        if (near_edge && pixel_uniform(seed, frame, kEdgeDrop, pixel) < options.edge_drop_probability) continue;
        if (pixel_uniform(seed, frame, kDropout, pixel) < options.dropout_probability) continue;
        // Box–Muller from two per-pixel uniforms.
        const double u1 = 1.0 - pixel_uniform(seed, frame, kNoiseU1, pixel);
        const double u2 = pixel_uniform(seed, frame, kNoiseU2, pixel);
        const double normal = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
        const double sigma = options.sigma_a + options.sigma_b * (z - options.sigma_z0) * (z - options.sigma_z0);
        const double noisy = z + sigma * normal;
        if (noisy <= 0.0) continue;
        const double disparity = std::round(disparity_scale / noisy * options.subpixel) / options.subpixel;
        if (disparity <= 0.0) continue;
        const double quantised = disparity_scale / disparity;
        if (quantised < options.z_min || quantised > options.z_max) continue;
        out(x, y) = static_cast<float>(quantised);
      }
    }
  });

  Random holes(hash64(seed, frame, kHoles));
  const int count = holes.integer(options.min_holes, options.max_holes);
  for (int i = 0; i < count; ++i) {
    const double cx = holes.uniform(0.0, w), cy = holes.uniform(0.0, h);
    const double ra = holes.uniform(options.min_hole_radius, options.max_hole_radius);
    const double rb = holes.uniform(options.min_hole_radius, options.max_hole_radius);
    const double angle = holes.uniform(0.0, std::numbers::pi);
    const double c = std::cos(angle), s = std::sin(angle);
    const double reach = std::max(ra, rb);
    for (int y = std::max(0, static_cast<int>(cy - reach)); y <= std::min(h - 1, static_cast<int>(cy + reach)); ++y)
      for (int x = std::max(0, static_cast<int>(cx - reach)); x <= std::min(w - 1, static_cast<int>(cx + reach)); ++x) {
        const double dx = x - cx, dy = y - cy;
        const double a = (c * dx + s * dy) / ra, b = (-s * dx + c * dy) / rb;
        if (a * a + b * b <= 1.0) out(x, y) = 0.0f;
      }
  }
  return out;
}

}  // namespace intrinsic::synth
