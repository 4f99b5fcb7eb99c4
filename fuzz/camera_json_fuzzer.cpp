// read_camera_json on arbitrary bytes (camera.json of an RGB-D sequence).

#include "fuzz_support.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = fuzz::input_file("camera.json", data, size);
  const auto file = fuzz::parse([&] { return io::read_camera_json(path); });
  if (!file) return 0;
  fuzz::check(!file->depth_scale || *file->depth_scale > 0.0, "depth_scale is not positive");
  // Width and height may be 0 (the images' size); otherwise the camera is a valid one.
  if (file->camera.width != 0) fuzz::expect_valid([&] { file->camera.validate(); }, "PinholeCamera::validate");
  return 0;
}
