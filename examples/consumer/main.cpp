// Uses the installed library through its umbrella header (so every installed header must compile
// on its own from the install tree): writes a small linear image as EXR, reads it back and
// checks that the pixels survived. Exits non-zero on any mismatch.
#include <cstdio>
#include <filesystem>

#include "intrinsic/intrinsic.hpp"

int main() {
  using namespace intrinsic;
  ImageF image(8, 4, 3);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x)
      for (int c = 0; c < 3; ++c) image(x, y, c) = srgb_to_linear((x + y + c) / 16.0f);

  const auto path = std::filesystem::temp_directory_path() / "intrinsic-consumer.exr";
  io::write_exr(path, image, {}, /*half=*/false);
  const ImageF back = io::read_image(path);
  std::filesystem::remove(path);
  for (std::size_t i = 0; i < image.size(); ++i)
    if (back.data()[i] != image.data()[i]) {
      std::fprintf(stderr, "consumer: pixel %zu differs\n", i);
      return 1;
    }
  std::printf("libintrinsic %s: consumer example ok\n", kVersionString);
  return 0;
}
