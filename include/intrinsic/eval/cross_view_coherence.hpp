#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/image.hpp"
#include "intrinsic/eval/error_statistics.hpp"
#include "intrinsic/io/colmap.hpp"

namespace intrinsic::eval {

// Where one photo sees a 3D point: its index in the photo list and the pixel, in this
// library's convention (centre of the top-left pixel at (0, 0)).
struct TrackObservation {
  int photo = 0;
  Eigen::Vector2f pixel = Eigen::Vector2f::Zero();
};

// The photos that see one 3D point. The point's position is not needed: the pixels already
// say where each photo sees it.
struct PointTrack {
  std::vector<TrackObservation> observations;
};

// Cross-view reflectance coherence of a photo collection: a 3D point's reflectance should be
// the same in every photo that sees it. For each track with at least min_observations
// observations, with the predicted albedo of photo k bilinearly interpolated in the log domain
// at the observed pixel, l_kc = log a_k,c (core's safe_log),
//   spread = mean_c sqrt( 1/n Σ_k (l_kc − mean_k l_kc)² )
// (the population standard deviation over the n observations, averaged over channels). The
// statistics are over tracks.
//
// Each photo's albedo is only defined up to scale (and under its own lighting a solver may pick
// a different one), so the result also holds the spreads after one global log offset s_k per
// photo (albedo scaled by exp(s_k)), chosen to minimise the total within-track variance
//   min_s Σ_tracks Σ_k Σ_c (l_kc + s_k − mean_k'(l_k'c + s_k'))²,
// with mean zero over each set of photos connected by tracks.
struct CrossViewCoherenceOptions {
  int min_observations = 2;
  double tolerance = 0.1;  // spreads <= tolerance count as coherent (log units)

  void validate() const;
};

struct CrossViewCoherence {
  ErrorStatistics raw;
  ErrorStatistics scale_aligned;
  std::vector<double> photo_log_offsets;  // s_k, one per photo
  std::size_t tracks_used = 0;
  std::size_t tracks_skipped = 0;  // fewer than min_observations observations

  std::string brief() const;
};

// `albedos[k]` is photo k's predicted albedo (linear, 1 or 3 channels, all alike). Throws
// InvalidArgument naming the track and observation when a photo index is out of range or a
// pixel lies outside its photo.
CrossViewCoherence cross_view_coherence(std::span<const ImageF> albedos,
                                        std::span<const PointTrack> tracks,
                                        const CrossViewCoherenceOptions& options = {});

// The tracks of a COLMAP model, photo k being the image with id image_ids[k]; observations in
// other images are dropped, and pixels are converted to this library's convention.
std::vector<PointTrack> tracks_from_colmap(const io::ColmapModel& model,
                                           std::span<const std::uint32_t> image_ids);

}  // namespace intrinsic::eval
