// read_colmap_model on a binary model: the input is an archive (fuzz_support.hpp) of cameras.bin,
// images.bin and points3D.bin; a file it lacks is absent from the model folder.

#include "colmap_model_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return intrinsic::fuzz::read_colmap_model_from(data, size, {"cameras.bin", "images.bin", "points3D.bin"});
}
