#pragma once

#include <span>
#include <string>
#include <vector>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/eval/error_statistics.hpp"

namespace intrinsic::eval {

// One frame of a decomposed RGB-D sequence.
struct SequenceFrame {
  ImageF albedo;  // predicted albedo, linear, 1 or 3 channels
  ImageF depth;   // metres, 1 channel, 0 = invalid
  Rigid3f world_from_camera = Rigid3f::Identity();
  ImageF mask;    // optional, 1 channel: pixels > 0 are evaluated as sources; empty = all
};

// Temporal reflectance stability: how much the predicted albedo of one surface point changes
// between the frames that see it. For every frame pair (i, j) with 0 < j − i <= max_frame_gap
// and every (every pixel_stride-th) evaluated pixel p of frame i with valid depth:
//   X = j_from_i · unproject_i(p, depth_i(p)),   q = project_j(X);
// the pair is rejected when X is behind camera j or q lies outside it, and as occluded or
// inconsistent when any bilinear neighbour of q with non-zero weight has invalid depth or
// |depth_j − X.z| > max_relative_depth_difference · X.z. Otherwise
//   Δ_c = log a_i,c(p) − log a_j,c(q)
// with log a_j bilinearly interpolated in the log domain (log = core's safe_log), and the error
// of the correspondence is mean_c |Δ_c|.
//
// Albedo is only defined up to scale, and a per-frame solver may pick a different one in every
// frame. So the result also holds the errors after one global log offset s_f per frame
// (albedo scaled by exp(s_f)), chosen by least squares,
//   min_s Σ_(i,j) Σ_p Σ_c (Δ_c + s_i − s_j)²,
// with mean zero over each set of frames connected by correspondences (frames without any
// keep 0). Report `raw` where the method claims a fixed scale (a fused reflectance volume) and
// `scale_aligned` to measure flicker in the pattern alone.
struct TemporalStabilityOptions {
  int max_frame_gap = 1;  // 1: consecutive frames only
  double max_relative_depth_difference = 0.02;
  // Correspondences with error <= tolerance count as stable (log units; 0.1 ≈ a 10.5 % ratio,
  // about the WHDR threshold δ).
  double tolerance = 0.1;
  int pixel_stride = 1;  // evaluate every n-th pixel in x and y of each source frame

  void validate() const;
};

struct TemporalStability {
  ErrorStatistics raw;
  ErrorStatistics scale_aligned;
  std::vector<double> frame_log_offsets;  // s_f, one per frame
  std::size_t pairs = 0;                  // frame pairs compared
  std::size_t candidates = 0;             // source pixels with valid depth (and mask)
  std::size_t outside = 0;                // projected behind or outside the other frame
  std::size_t occluded = 0;               // failed the depth test
  // raw.count + outside + occluded == candidates

  std::string brief() const;
};

// All frames share `camera` and must have its size. Memory: the log albedo of max_frame_gap + 1
// frames at a time, and 4·C bytes for every correspondence found (pixel_stride thins them).
TemporalStability temporal_stability(std::span<const SequenceFrame> frames,
                                     const PinholeCamera& camera,
                                     const TemporalStabilityOptions& options = {});

}  // namespace intrinsic::eval
