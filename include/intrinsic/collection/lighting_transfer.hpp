#pragma once

#include <span>
#include <vector>

#include "intrinsic/collection/linear_solver.hpp"
#include "intrinsic/collection/photo_collection.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/termination.hpp"

namespace intrinsic::collection {

// Lighting transfer (Laffont et al. 2012, Sec. 6.3): the illumination of a source photo is
// carried to a target photo through the 3D points both see and propagated over the target by
// the matting-Laplacian smoothness prior (eq. 10-11); the relit target is its reflectance times
// the transferred illumination.
struct TransferOptions {
  double constraint_weight = 1.0;  // S_target(x_target(p)) = S_source(x_source(p)) per point
  double smoothness_weight = 1.0;
  // Pulls pixels far from any point toward the mean transferred illumination (per channel), so
  // the system is definite; small, so it only matters where nothing else constrains.
  double regularization_weight = 1e-3;
  double epsilon = 1e-6;
  LinearSolverOptions linear_solver;

  void validate() const;  // throws InvalidArgument naming the bad field
};

struct TransferResult {
  ImageF illumination;  // the target's transferred illumination, 3 channels
  ImageF relit;         // target reflectance ⊙ transferred illumination
  std::size_t shared_points = 0;
  // No convergence when a CG solve stopped at cg_max_iterations: its last iterate is kept.
  Termination termination;
};

// `points`: the point indices to use as correspondences (all when empty). Throws InvalidArgument
// when a photo index is out of range, sizes mismatch, or the photos share no point.
TransferResult transfer_lighting(const PhotoCollection& collection, int source_photo, const ImageF& source_illumination,
                                 int target_photo, const ImageF& target_reflectance, std::span<const int> points = {},
                                 const TransferOptions& options = {});

}  // namespace intrinsic::collection
