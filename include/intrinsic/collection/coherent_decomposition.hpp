#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "intrinsic/collection/ambient_occlusion.hpp"
#include "intrinsic/collection/illumination_solver.hpp"
#include "intrinsic/collection/pair_sampling.hpp"
#include "intrinsic/collection/photo_collection.hpp"
#include "intrinsic/collection/point_normals.hpp"
#include "intrinsic/collection/point_resampling.hpp"
#include "intrinsic/collection/reflectance_ratios.hpp"
#include "intrinsic/core/image.hpp"

namespace intrinsic::collection {

// Coherent intrinsic images from a photo collection (Laffont et al. 2012), every stage with the
// paper's settings by default.
struct CoherentOptions {
  NormalOptions normals;
  ResamplingOptions resampling;
  PairSamplingOptions pairs;
  RatioOptions ratios;
  bool ambient_occlusion = false;  // the eq. 4 correction of the ratios
  AmbientOcclusionOptions occlusion;
  IlluminationOptions illumination;

  void validate() const;  // throws InvalidArgument naming the bad field
};

// The counts of the paper's Table 1.
struct CollectionCounts {
  std::size_t decomposed = 0;         // Nd
  std::size_t ratio_images = 0;       // Nr
  std::size_t reconstructed = 0;      // Prec
  std::size_t selected = 0;           // Psel
  std::size_t candidate_pairs = 0;    // Ccand
  std::size_t reliable_pairs = 0;     // Cpair
  std::size_t coherence = 0;          // Ccoher: points with a coherence term
};

struct CoherentSummary {
  CollectionCounts counts;
  std::vector<std::pair<std::string, double>> stage_seconds;  // in pipeline order
  IlluminationSummary illumination;
  ResamplingResult resampling;  // selected indices and drop counts
  std::size_t pairs_rejected_too_few = 0;
  std::size_t pairs_rejected_spread = 0;
  int grid_cells = 0;
  double scene_extent = 0.0;
  double total_seconds = 0.0;

  // The end of the pipeline's one iterative stage, the illumination solve.
  const Termination& termination() const { return illumination.termination; }
  std::string brief() const;
};

struct CoherentResult {
  // Per decomposed photo, in collection.decomposed order: linear RGB reflectance and illumination
  // (radiance = albedo ⊙ illumination).
  std::vector<ImageF> albedo;
  std::vector<ImageF> illumination;
  std::vector<Eigen::Vector3f> normals;  // per point of the collection
  std::vector<PairRatio> ratios;         // the reliable pairs
  CoherentSummary summary;
};

CoherentResult decompose_collection(const PhotoCollection& collection, const CoherentOptions& options = {},
                                    const ProgressCallback& progress = {});

}  // namespace intrinsic::collection
