#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "intrinsic/core/image.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::strokes {

struct FloodFillOptions {
  // A voxel (pixel) joins when its reflectance lies within this Euclidean RGB distance of the
  // stroke's mean reflectance (linear RGB, the paper's eps_fill).
  float epsilon = 0.1f;
  // Stop after this many filled voxels or pixels (0: no bound), against a fill that leaks over
  // a whole scene of similar colour. The last round is cut to its first voxels (pixels) in
  // index order, so that the cut does not depend on the thread count either.
  std::int64_t max_size = 0;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

struct FloodFillSummary {
  std::int64_t seeds = 0;    // voxels (pixels) of the stroke before the fill
  std::int64_t filled = 0;   // added by the fill
  int rounds = 0;            // frontier advances
  bool size_limit_reached = false;  // filled reached max_size and the fill stopped there
  Eigen::Vector3f mean_reflectance = Eigen::Vector3f::Zero();  // of the seeds, linear RGB
  double seconds = 0.0;

  std::string brief() const;
};

// The data-parallel flood fill of section 5.2 over the sparse grid: starting from the voxels
// whose stroke id is `id`, a frontier list advances over the 26-neighbourhood (across block
// borders), with a visited mask, adding every surface voxel (observed reflectance, reflectance
// weight > 0) without a stroke whose reflectance exp(log_reflectance) lies within epsilon of the
// mean reflectance of the seeds. Voxels of other strokes are neither taken nor crossed. Each
// frontier is processed on core's parallel_for; the filled set does not depend on the thread
// count. Seeds without reflectance are kept but do not count towards the mean; with no seed
// that has reflectance nothing is filled.
FloodFillSummary flood_fill(volume::TsdfVolume& volume, std::uint8_t id, const FloodFillOptions& options = {});

// The same over an image, for single images: from the pixels where `ids` is `id`, over the
// 8-neighbourhood, adding pixels with id 0 whose `reflectance` (linear RGB, 3 channels, e.g. a
// first decomposition's albedo) lies within epsilon of the seeds' mean. Writes `id` into the
// filled pixels of `ids`. Pixels with `mask` <= 0.5 (when a mask is given) are never filled;
// seeds there (or with non-finite reflectance) are kept but do not count towards the mean.
FloodFillSummary flood_fill(ImageU8& ids, std::uint8_t id, const ImageF& reflectance,
                            const FloodFillOptions& options = {}, const ImageF& mask = {});

}  // namespace intrinsic::strokes
