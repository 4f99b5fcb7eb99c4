// COLMAP's dense point cloud: fused.ply through read_ply, fused.ply.vis as written by COLMAP's
// stereo fusion (see ColmapDensePoints::visibility for what its indices refer to).

#include "byte_reader.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/ply.hpp"

namespace intrinsic::io {
namespace {

std::vector<std::vector<std::uint32_t>> read_visibility(const std::filesystem::path& path, std::size_t points,
                                                        const std::filesystem::path& ply) {
  detail::ByteReader in(path);
  const std::uint64_t count = in.count();
  if (count != points)
    throw ParseError(path.string(), "lists " + std::to_string(count) + " points, " + ply.filename().string() +
                                        " has " + std::to_string(points));
  std::vector<std::vector<std::uint32_t>> visibility(points);
  for (std::size_t i = 0; i < points; ++i) {
    in.begin_record("point " + std::to_string(i));
    const auto images = in.take<std::uint32_t>();
    in.expect_items(images, sizeof(std::uint32_t), "image indices");
    visibility[i].resize(images);
    for (std::uint32_t& index : visibility[i]) index = in.take<std::uint32_t>();
  }
  in.expect_end();
  return visibility;
}

}  // namespace

ColmapDensePoints read_colmap_fused(const std::filesystem::path& fused_ply) {
  PlyMesh mesh = read_ply(fused_ply);
  ColmapDensePoints out;
  out.positions = std::move(mesh.positions);
  out.normals = std::move(mesh.normals);
  out.colors = std::move(mesh.colors);
  std::filesystem::path vis = fused_ply;
  vis += ".vis";
  if (std::filesystem::is_regular_file(vis)) out.visibility = read_visibility(vis, out.positions.size(), fused_ply);
  return out;
}

}  // namespace intrinsic::io
