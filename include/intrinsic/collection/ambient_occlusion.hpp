#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace intrinsic::collection {

// Ambient occlusion α(p) of the points (Laffont et al. 2012, Sec. 4.1, eq. 4): the cosine-
// weighted fraction of the hemisphere around the normal from which a ray escapes the scene.
//
// Proxy surface: instead of a Poisson mesh, each point is splatted as a disc (in its tangent
// plane, radius = the distance to its `disc_neighbour`-th nearest neighbour) into a voxel
// occupancy grid; rays are marched through the grid (3D DDA) from `start_offset` voxels above
// the point and are blocked by any occupied voxel. Averaging over the hemisphere makes the
// estimate tolerant of holes and noise in the proxy, as the paper notes for its mesh.
struct AmbientOcclusionOptions {
  int rays = 128;                // cosine-weighted directions per point (stratified)
  int disc_neighbour = 6;        // disc radius = distance to this nearest neighbour
  int grid_resolution = 256;     // voxels along the longest side of the bounding box
  double start_offset = 2.0;     // voxels between the point and a ray's first sample
  std::uint64_t seed = 7;

  void validate() const;  // throws InvalidArgument naming the bad field
};

std::vector<float> ambient_occlusion(std::span<const Eigen::Vector3f> positions,
                                     std::span<const Eigen::Vector3f> normals,
                                     const AmbientOcclusionOptions& options = {});

}  // namespace intrinsic::collection
