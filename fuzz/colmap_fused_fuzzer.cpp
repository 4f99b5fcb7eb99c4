// read_colmap_fused on COLMAP's dense point cloud: the input is an archive (fuzz_support.hpp)
// of fused.ply and fused.ply.vis (the visibility file); a file it lacks is absent.

#include "fuzz_support.hpp"
#include "intrinsic/io/colmap.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fuzz::fs::path& folder = fuzz::scratch_dir();
  fuzz::lay_out(folder, data, size, {"fused.ply", "fused.ply.vis"});
  const auto points = fuzz::parse([&] { return io::read_colmap_fused(folder / "fused.ply"); });
  if (!points) return 0;
  const std::size_t n = points->positions.size();
  fuzz::check(points->normals.empty() || points->normals.size() == n, "normals do not match the points");
  fuzz::check(points->colors.empty() || points->colors.size() == n, "colours do not match the points");
  fuzz::check(points->visibility.empty() || points->visibility.size() == n, "visibility does not match the points");
  return 0;
}
