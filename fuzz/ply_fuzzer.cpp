// read_ply on arbitrary bytes (ASCII and binary little-endian PLY).

#include "fuzz_support.hpp"
#include "intrinsic/io/ply.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = fuzz::input_file("mesh.ply", data, size);
  const auto mesh = fuzz::parse([&] { return io::read_ply(path); });
  if (!mesh) return 0;
  // Array sizes and face indices, which every consumer of a mesh relies on (PlyMesh::validate
  // checks more: extra property names, which the reader keeps as the file spells them).
  const std::size_t n = mesh->positions.size();
  fuzz::check(mesh->normals.empty() || mesh->normals.size() == n, "normals do not match the vertices");
  fuzz::check(mesh->colors.empty() || mesh->colors.size() == n, "colours do not match the vertices");
  for (const auto& [name, values] : mesh->vertex_properties)
    fuzz::check(values.size() == n, "vertex property '" + name + "' does not match the vertices");
  for (const Eigen::Vector3i& face : mesh->faces)
    fuzz::check((face.array() >= 0).all() && (face.array() < static_cast<int>(n)).all(), "a face index is out of range");
  return 0;
}
