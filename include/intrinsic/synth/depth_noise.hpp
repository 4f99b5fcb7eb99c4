#pragma once

#include <cstdint>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"

namespace intrinsic::synth {

// A Kinect-v1-like depth sensor model, the one documented for ../shared/data/synth-room
// (README, "depth_noisy"), applied in this order:
//  1. axial Gaussian noise, sigma(z) = sigma_a + sigma_b (z - sigma_z0)^2 (Nguyen et al. 2012);
//  2. disparity quantisation of a structured-light sensor with baseline `baseline`:
//     d = fx b / z rounded to 1/subpixel px, z = fx b / d;
//  3. holes: z outside [z_min, z_max]; pixels within the 3x3 neighbourhood of a depth jump
//     (neighbours differing by more than edge_relative · z, or valid next to invalid) dropped with
//     probability edge_drop_probability; single-pixel dropout with dropout_probability; and
//     min_holes..max_holes elliptical holes with radii in [min_hole_radius, max_hole_radius] px.
// 0 = invalid, as in the clean depth.
struct DepthNoiseOptions {
  double sigma_a = 0.0012;  // m
  double sigma_b = 0.0019;  // 1/m
  double sigma_z0 = 0.4;    // m
  double baseline = 0.075;  // m
  double subpixel = 8.0;    // disparity steps per pixel
  double z_min = 0.4;       // m
  double z_max = 6.0;       // m
  double edge_relative = 0.05;
  double edge_drop_probability = 0.6;
  double dropout_probability = 0.002;
  int min_holes = 2;
  int max_holes = 6;
  double min_hole_radius = 3.0;   // px
  double max_hole_radius = 12.0;  // px

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// The noisy version of `depth` (metres, 1 channel, 0 = invalid) seen by `camera` (its fx sets
// the disparity scale). Every random draw is a function of (seed, frame, pixel), so the result
// does not depend on the thread count.
ImageF add_depth_noise(const ImageF& depth, const PinholeCamera& camera, const DepthNoiseOptions& options,
                       std::uint64_t seed, std::uint64_t frame);

}  // namespace intrinsic::synth
