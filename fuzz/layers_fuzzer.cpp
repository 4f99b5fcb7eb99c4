// read_layers on arbitrary bytes as an EXR of intrinsic layers (io/layers.hpp).

#include "fuzz_support.hpp"
#include "openimageio_options.hpp"
#include "intrinsic/io/layers.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool configured = (fuzz::configure_openimageio(), true);
  (void)configured;
  const auto path = fuzz::input_file("layers.exr", data, size);
  const auto layers = fuzz::parse([&] { return io::read_layers(path); });
  if (!layers) return 0;
  // The shapes read_layers documents; values need not fit in half (a float EXR may hold more).
  const int w = layers->input.width();
  const int h = layers->input.height();
  fuzz::check(w > 0 && h > 0 && layers->input.channels() == 3, "input is not a non-empty RGB image");
  fuzz::check(layers->albedo.same_size(w, h) && layers->albedo.channels() == 3, "albedo has the wrong shape");
  fuzz::check(layers->shading.same_size(w, h) && layers->shading.channels() == 3, "shading has the wrong shape");
  fuzz::check(layers->stroke_id.empty() || (layers->stroke_id.same_size(w, h) && layers->stroke_id.channels() == 1),
              "stroke_id has the wrong shape");
  fuzz::check(layers->mask.empty() || (layers->mask.same_size(w, h) && layers->mask.channels() == 1),
              "mask has the wrong shape");
  return 0;
}
