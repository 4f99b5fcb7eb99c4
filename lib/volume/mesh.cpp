#include "intrinsic/volume/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "cube_cases.hpp"
#include "voxel_kernels.hpp"

namespace intrinsic::volume {
namespace {

// Vertices on the edges that start at one block's voxels, keyed by local voxel * 3 + axis
// (ascending, as the voxels are visited in index order).
struct BlockVertices {
  std::vector<std::uint16_t> keys;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // zero where the TSDF gradient is not known
  std::vector<Eigen::Vector3f> log_reflectance;
  std::vector<float> reflectance_weight;
  std::vector<std::uint8_t> stroke_id;
};

// Voxel access around a block, at local coordinates -8..15 per axis: the block and its 26
// neighbours.
class BlockNeighbourhood {
 public:
  BlockNeighbourhood(const TsdfVolume& volume, std::int64_t block) {
    const Eigen::Vector3i& coordinates = volume.block_coordinates(block);
    for (int dz = -1, k = 0; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx, ++k)
          blocks_[k] = k == 13 ? block : volume.find_block(coordinates + Eigen::Vector3i(dx, dy, dz));
  }
  std::int64_t block(int slot) const { return blocks_[slot]; }
  // -1 when the voxel's block is not allocated.
  std::int64_t voxel(int x, int y, int z) const {
    const std::int64_t b = blocks_[slot_of(x, y, z)];
    return b < 0 ? -1 : b * kBlockVoxels + local_of(x, y, z);
  }
  static int slot_of(int x, int y, int z) { return ((x >> 3) + 1) + 3 * ((y >> 3) + 1) + 9 * ((z >> 3) + 1); }
  static int local_of(int x, int y, int z) { return (x & 7) | ((y & 7) << 3) | ((z & 7) << 6); }

 private:
  std::array<std::int64_t, 27> blocks_{};
};

// Central-difference gradient of the TSDF at a voxel (per voxel unit); zero when a neighbour
// is unknown.
template <typename T>
Eigen::Vector3f voxel_gradient(const detail::GridView<T>& view, const BlockNeighbourhood& around,
                               const Eigen::Vector3i& voxel) {
  Eigen::Vector3f gradient;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3i plus = voxel + Eigen::Vector3i::Unit(axis), minus = voxel - Eigen::Vector3i::Unit(axis);
    const std::int64_t a = around.voxel(plus.x(), plus.y(), plus.z()), b = around.voxel(minus.x(), minus.y(), minus.z());
    if (a < 0 || b < 0 || !detail::observed(view, static_cast<std::size_t>(a)) ||
        !detail::observed(view, static_cast<std::size_t>(b)))
      return Eigen::Vector3f::Zero();
    gradient[axis] = 0.5f * (detail::decode(view.tsdf[a]) - detail::decode(view.tsdf[b]));
  }
  return gradient;
}

template <typename T>
BlockVertices edge_vertices(const detail::GridView<T>& view, const TsdfVolume& volume, std::int64_t block,
                            bool attributes) {
  const BlockNeighbourhood around(volume, block);
  const Eigen::Vector3i first = volume.block_coordinates(block) * kBlockSide;
  BlockVertices out;
  for (int z = 0; z < kBlockSide; ++z)
    for (int y = 0; y < kBlockSide; ++y)
      for (int x = 0; x < kBlockSide; ++x) {
        const auto i = static_cast<std::size_t>(around.voxel(x, y, z));
        if (!detail::observed(view, i)) continue;
        const float f0 = detail::decode(view.tsdf[i]);
        for (int axis = 0; axis < 3; ++axis) {
          const Eigen::Vector3i next = Eigen::Vector3i(x, y, z) + Eigen::Vector3i::Unit(axis);
          const std::int64_t j = around.voxel(next.x(), next.y(), next.z());
          if (j < 0 || !detail::observed(view, static_cast<std::size_t>(j))) continue;
          const float f1 = detail::decode(view.tsdf[j]);
          if ((f0 < 0.0f) == (f1 < 0.0f)) continue;
          const float t = f0 / (f0 - f1);
          Eigen::Vector3f position = (first + Eigen::Vector3i(x, y, z)).cast<float>().array() + 0.5f;
          position[axis] += t;
          out.keys.push_back(static_cast<std::uint16_t>(BlockNeighbourhood::local_of(x, y, z) * 3 + axis));
          out.positions.push_back(position * view.voxel_size);
          const Eigen::Vector3f g0 = voxel_gradient(view, around, {x, y, z}), g1 = voxel_gradient(view, around, next);
          const Eigen::Vector3f gradient = (1 - t) * g0 + t * g1;
          const float norm = gradient.norm();
          out.normals.push_back(g0 != Eigen::Vector3f::Zero() && g1 != Eigen::Vector3f::Zero() && norm > 0.0f
                                    ? Eigen::Vector3f(gradient / norm)
                                    : Eigen::Vector3f::Zero());
          if (!attributes) continue;
          const auto k = static_cast<std::size_t>(j);
          const std::uint8_t w0 = view.reflectance_weight[i], w1 = view.reflectance_weight[k];
          const Eigen::Map<const Eigen::Vector3f> r0(view.log_reflectance + 3 * i), r1(view.log_reflectance + 3 * k);
          // Along the edge between the ends that carry a reflectance.
          const float s = w0 == 0 ? 1.0f : w1 == 0 ? 0.0f : t;
          out.log_reflectance.push_back(w0 == 0 && w1 == 0 ? Eigen::Vector3f::Zero() : Eigen::Vector3f((1 - s) * r0 + s * r1));
          out.reflectance_weight.push_back((1 - t) * static_cast<float>(w0) + t * static_cast<float>(w1));
          // The nearer end's stroke, among the ends that carry attributes.
          const bool a0 = detail::has_attributes(view, i), a1 = detail::has_attributes(view, k);
          out.stroke_id.push_back(a0 && (!a1 || t < 0.5f) ? view.stroke_id[i] : a1 ? view.stroke_id[k] : 0);
        }
      }
  return out;
}

template <typename T>
std::vector<Eigen::Vector3i> block_triangles(const detail::GridView<T>& view, const TsdfVolume& volume,
                                             std::int64_t block, const std::vector<BlockVertices>& vertices,
                                             const std::vector<std::int64_t>& vertex_offset) {
  const BlockNeighbourhood around(volume, block);
  const auto& cases = detail::cube_cases();
  const auto& edges = detail::cube_edges();
  std::vector<Eigen::Vector3i> out;
  auto vertex_id = [&](int x, int y, int z, int axis) -> std::int64_t {
    const std::int64_t owner = around.block(BlockNeighbourhood::slot_of(x, y, z));
    const BlockVertices& list = vertices[static_cast<std::size_t>(owner)];
    const auto key = static_cast<std::uint16_t>(BlockNeighbourhood::local_of(x, y, z) * 3 + axis);
    const auto it = std::lower_bound(list.keys.begin(), list.keys.end(), key);
    if (it == list.keys.end() || *it != key) return -1;
    return vertex_offset[static_cast<std::size_t>(owner)] + (it - list.keys.begin());
  };
  for (int z = 0; z < kBlockSide; ++z)
    for (int y = 0; y < kBlockSide; ++y)
      for (int x = 0; x < kBlockSide; ++x) {
        int index = 0;
        bool observed = true;
        for (int c = 0; c < 8 && observed; ++c) {
          const Eigen::Vector3i corner = Eigen::Vector3i(x, y, z) + detail::corner_offset(c);
          const std::int64_t v = around.voxel(corner.x(), corner.y(), corner.z());
          observed = v >= 0 && detail::observed(view, static_cast<std::size_t>(v));
          if (observed && detail::decode(view.tsdf[v]) < 0.0f) index |= 1 << c;
        }
        if (!observed || index == 0 || index == 255) continue;
        const detail::CubeCase& cube = cases[static_cast<std::size_t>(index)];
        for (int t = 0; t < cube.triangle_count; ++t) {
          Eigen::Vector3i triangle;
          for (int k = 0; k < 3; ++k) {
            const detail::CubeEdge& edge = edges[cube.edges[static_cast<std::size_t>(3 * t + k)]];
            const Eigen::Vector3i owner = Eigen::Vector3i(x, y, z) + detail::corner_offset(edge.corner);
            triangle[k] = static_cast<int>(vertex_id(owner.x(), owner.y(), owner.z(), edge.axis));
          }
          // Every crossing edge of an observed cube has its vertex; guard all the same.
          if ((triangle.array() >= 0).all()) out.push_back(triangle);
        }
      }
  return out;
}

template <typename T>
TriangleMesh extract(const detail::GridView<T>& view, const TsdfVolume& volume, bool attributes) {
  const std::int64_t blocks = volume.block_count();
  std::vector<BlockVertices> vertices(static_cast<std::size_t>(blocks));
  parallel_for(blocks, [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t b = first; b < last; ++b) vertices[static_cast<std::size_t>(b)] = edge_vertices(view, volume, b, attributes);
  });
  std::vector<std::int64_t> vertex_offset(static_cast<std::size_t>(blocks) + 1, 0);
  for (std::size_t b = 0; b < vertices.size(); ++b)
    vertex_offset[b + 1] = vertex_offset[b] + static_cast<std::int64_t>(vertices[b].keys.size());
  std::vector<std::vector<Eigen::Vector3i>> triangles(static_cast<std::size_t>(blocks));
  parallel_for(blocks, [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t b = first; b < last; ++b)
      triangles[static_cast<std::size_t>(b)] = block_triangles(view, volume, b, vertices, vertex_offset);
  });

  // Keep the vertices that some triangle uses, in block order.
  const std::int64_t total = vertex_offset.back();
  std::vector<int> remap(static_cast<std::size_t>(total), -1);
  for (const auto& list : triangles)
    for (const Eigen::Vector3i& t : list)
      for (int k = 0; k < 3; ++k) remap[static_cast<std::size_t>(t[k])] = 0;
  TriangleMesh mesh;
  for (std::size_t b = 0; b < vertices.size(); ++b) {
    const BlockVertices& list = vertices[b];
    for (std::size_t k = 0; k < list.keys.size(); ++k) {
      int& id = remap[static_cast<std::size_t>(vertex_offset[b]) + k];
      if (id < 0) continue;
      id = static_cast<int>(mesh.positions.size());
      mesh.positions.push_back(list.positions[k]);
      mesh.normals.push_back(list.normals[k]);
      if (!attributes) continue;
      mesh.log_reflectance.push_back(list.log_reflectance[k]);
      mesh.reflectance_weight.push_back(list.reflectance_weight[k]);
      mesh.stroke_id.push_back(list.stroke_id[k]);
    }
  }
  // Where the TSDF gradient is unknown (next to unobserved voxels): area-weighted face normals.
  std::vector<Eigen::Vector3f> face_normals(mesh.positions.size(), Eigen::Vector3f::Zero());
  for (const auto& list : triangles)
    for (const Eigen::Vector3i& t : list) {
      const Eigen::Vector3i face(remap[static_cast<std::size_t>(t[0])], remap[static_cast<std::size_t>(t[1])],
                                 remap[static_cast<std::size_t>(t[2])]);
      mesh.faces.push_back(face);
      const Eigen::Vector3f& a = mesh.positions[static_cast<std::size_t>(face[0])];
      // Twice the area times the unit normal.
      const Eigen::Vector3f n = (mesh.positions[static_cast<std::size_t>(face[1])] - a)
                                    .cross(mesh.positions[static_cast<std::size_t>(face[2])] - a);
      for (int k = 0; k < 3; ++k) face_normals[static_cast<std::size_t>(face[k])] += n;
    }
  for (std::size_t i = 0; i < mesh.normals.size(); ++i) {
    if (mesh.normals[i] != Eigen::Vector3f::Zero()) continue;
    const float norm = face_normals[i].norm();
    if (norm > 0.0f) mesh.normals[i] = face_normals[i] / norm;
  }
  return mesh;
}

}  // namespace

std::string TriangleMesh::brief() const {
  char text[128];
  std::snprintf(text, sizeof text, "%zu vertices, %zu triangles%s", positions.size(), faces.size(),
                log_reflectance.empty() ? "" : ", with attributes");
  return text;
}

void MeshOptions::validate() const {
  if (min_weight < 1 || min_weight > 255) throw InvalidArgument("MeshOptions.min_weight must be in 1..255");
}

TriangleMesh extract_mesh(const TsdfVolume& volume, const MeshOptions& options) {
  options.validate();
  const bool attributes = options.attributes && volume.has_attributes();
  return detail::with_view(volume, options.min_weight,
                           [&](const auto& view) { return extract(view, volume, attributes); });
}

io::PlyMesh to_ply(const TriangleMesh& mesh) {
  io::PlyMesh ply;
  ply.positions = mesh.positions;
  ply.normals = mesh.normals;
  ply.faces = mesh.faces;
  if (!mesh.log_reflectance.empty()) {
    std::vector<float> r, g, b, albedo_r, albedo_g, albedo_b, weight, stroke;
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
      const Eigen::Vector3f& l = mesh.log_reflectance[i];
      io::Color8 colour;
      for (int c = 0; c < 3; ++c)
        colour[c] = static_cast<std::uint8_t>(std::lround(255.0f * linear_to_srgb(std::exp(l[c]))));
      ply.colors.push_back(colour);
      r.push_back(l.x());
      g.push_back(l.y());
      b.push_back(l.z());
      albedo_r.push_back(std::exp(l.x()));
      albedo_g.push_back(std::exp(l.y()));
      albedo_b.push_back(std::exp(l.z()));
      weight.push_back(mesh.reflectance_weight[i]);
      stroke.push_back(static_cast<float>(mesh.stroke_id[i]));
    }
    ply.vertex_properties = {{"albedo_r", albedo_r},          {"albedo_g", albedo_g},
                             {"albedo_b", albedo_b},          {"log_reflectance_r", r},
                             {"log_reflectance_g", g},        {"log_reflectance_b", b},
                             {"reflectance_weight", weight}, {"stroke_id", stroke}};
  }
  ply.validate();
  return ply;
}

}  // namespace intrinsic::volume
