#pragma once

#include <cstddef>
#include <vector>

#include "intrinsic/collection/photo_collection.hpp"

namespace intrinsic::collection {

// Point-cloud resampling (Laffont et al. 2012, Sec. 6, "Point cloud resampling").
struct ResamplingOptions {
  std::size_t max_points = 200'000;
  // A point is dropped when the variance of the radiance over the 3x3 pixels around it
  // (per channel, averaged over channels) exceeds this in the median decomposed photo that sees
  // it: such points lie on edges, where radiance mixes reflectances differently in each photo.
  double max_edge_variance = 4e-3;

  void validate() const;  // throws InvalidArgument naming the bad field
};

struct ResamplingResult {
  std::vector<int> selected;  // point indices, ascending
  std::size_t dropped_on_edges = 0;
  std::size_t dropped_over_limit = 0;
};

// Greedy selection so that at most one selected point lands on each pixel of each decomposed
// photo: the pixels of the decomposed photos are visited in order (photo, then row-major); at a
// pixel no selected point covers yet, the point seen by the most photos among those landing
// there whose pixels in all decomposed photos are still free is selected (ties: lowest index).
// Only points seen by a decomposed photo can be selected. Edge points are dropped, then the
// max_points points seen by the most photos are kept.
ResamplingResult resample_points(const PhotoCollection& collection, const ResamplingOptions& options = {});

}  // namespace intrinsic::collection
