#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/io/colmap.hpp"
#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/scene.hpp"

namespace intrinsic::synth {

// How the exact sparse model of a photo collection is sampled.
struct TrackOptions {
  // Surface points sampled per view on a jittered pixel grid, before points seen by fewer than
  // min_track_length views are dropped.
  int points_per_view = 400;
  int min_track_length = 2;
  // A view observes a point only when |normal · viewing ray| is at least this (no grazing views).
  double min_view_cosine = 0.1;
  // A view sees a point when its ray toward the point first meets the point's object within this
  // distance (metres) of the point.
  double visibility_tolerance = 1e-3;
  std::uint64_t seed = 0;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// Where `point` (world, on object `object`) appears in a camera (library pixel convention), if
// the camera sees it unoccluded, inside the image and not at a grazing angle.
std::optional<Eigen::Vector2d> observe(const Scene& scene, const PinholeCamera& camera, const Rigid3d& world_from_camera,
                                       const Eigen::Vector3d& point, int object, const TrackOptions& options);

// An exact COLMAP model of the views: one PINHOLE camera (id 1; principal point in COLMAP's
// pixel convention, io::kColmapPixelOffset), images 1..N named "<view name>.png" with their
// exact poses, and 3D points sampled on visible surfaces, each with a track of every view that
// observes it (observe()), whose 2D points are the exact projections (COLMAP convention). Point
// colours are the mean sRGB of the point's rendered radiance over its track; errors are 0.
io::ColmapModel make_colmap_model(const Scene& scene, const PinholeCamera& camera,
                                  const std::vector<CollectionView>& views, const TrackOptions& options);

}  // namespace intrinsic::synth
