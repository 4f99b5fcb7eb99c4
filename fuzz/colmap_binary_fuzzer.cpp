// read_colmap_model on a binary model: the input is an archive (fuzz_support.hpp) of cameras.bin,
// images.bin and points3D.bin; a file it lacks is absent from the model folder.

#include "fuzz_support.hpp"
#include "intrinsic/io/colmap.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::fs::path folder = [] {
    const fuzz::fs::path path = fuzz::scratch_dir() / "sparse";
    fuzz::fs::create_directories(path);
    return path;
  }();
  fuzz::lay_out(folder, data, size, {"cameras.bin", "images.bin", "points3D.bin"});
  const auto model = fuzz::parse([&] { return io::read_colmap_model(folder); });
  if (!model) return 0;
  fuzz::expect_valid([&] { model->check_consistency("fuzz"); }, "ColmapModel::check_consistency");
  return 0;
}
