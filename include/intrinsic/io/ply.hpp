#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace intrinsic::io {

using Color8 = Eigen::Matrix<std::uint8_t, 3, 1>;

// A point cloud or triangle mesh. Optional arrays are empty or have one entry per vertex.
struct PlyMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Color8> colors;
  // Extra float vertex properties, e.g. {"albedo_r", values}.
  std::vector<std::pair<std::string, std::vector<float>>> vertex_properties;
  std::vector<Eigen::Vector3i> faces;

  // Throws InvalidArgument when an optional array's size does not match, or a face index is
  // out of range.
  void validate() const;
};

// Binary little-endian PLY (x y z [nx ny nz] [red green blue] [extra floats]; faces as
// "list uchar int vertex_indices"), written atomically. Readable by Open3D and MeshLab.
void write_ply(const std::filesystem::path& path, const PlyMesh& mesh);

// Reads binary little-endian or ASCII PLY with vertex and face elements: positions, and where
// present normals, 8-bit colours, other float/double vertex properties and triangle faces
// (polygons are fan-triangulated). Other elements are skipped. Throws ParseError naming the
// file for malformed headers or short data.
PlyMesh read_ply(const std::filesystem::path& path);

}  // namespace intrinsic::io
