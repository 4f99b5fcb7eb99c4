// read_colmap_model on a text model: the input is an archive (fuzz_support.hpp) of cameras.txt,
// images.txt and points3D.txt; a file it lacks is absent from the model folder.

#include "colmap_model_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return intrinsic::fuzz::read_colmap_model_from(data, size, {"cameras.txt", "images.txt", "points3D.txt"});
}
