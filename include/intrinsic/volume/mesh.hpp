#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/io/ply.hpp"
#include "intrinsic/volume/tsdf_volume.hpp"

namespace intrinsic::volume {

// A triangle mesh of the volume's zero level set; attribute arrays are empty or per vertex.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;  // world, metres
  // Unit, out of the surface: the TSDF's central-difference gradient interpolated along the
  // vertex's edge, or where a neighbour voxel is unknown the area-weighted face normal.
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3f> log_reflectance;
  std::vector<float> reflectance_weight;
  std::vector<std::uint8_t> stroke_id;
  std::vector<Eigen::Vector3i> faces;  // counter-clockwise seen from outside

  std::string brief() const;
};

struct MeshOptions {
  // Voxels observed fewer times count as unknown; cubes with an unknown corner are skipped.
  int min_weight = 1;
  // Interpolate log-reflectance and stroke ids (when the volume stores them).
  bool attributes = true;

  void validate() const;
};

// Marching cubes over every cell of 8 voxel centres. The triangulation of each of the 256 sign
// cases is derived from the cube's faces: on a face whose four corners alternate in sign the
// negative corners are cut off separately, a rule that depends on the face alone, so that the
// two cubes sharing a face agree and the mesh is closed wherever the field is observed. Vertices
// lie on cell edges at the linear zero crossing, one per edge, shared by the triangles around
// it; attributes are interpolated along the edge (stroke ids from the nearer end). The output
// does not depend on the thread count.
TriangleMesh extract_mesh(const TsdfVolume& volume, const MeshOptions& options = {});

// The mesh as PLY data: positions, normals, faces and, with attributes, 8-bit sRGB colours of
// the albedo exp(log-reflectance) plus float properties albedo_r/g/b (linear),
// log_reflectance_r/g/b, reflectance_weight and stroke_id.
io::PlyMesh to_ply(const TriangleMesh& mesh);

}  // namespace intrinsic::volume
