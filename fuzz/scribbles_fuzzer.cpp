// read_scribbles on arbitrary bytes as a scribble mask PNG (docs/strokes.md).

#include "fuzz_support.hpp"
#include "openimageio_options.hpp"
#include "intrinsic/io/stroke_file.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool configured = (fuzz::configure_openimageio(), true);
  (void)configured;
  const auto path = fuzz::input_file("scribbles.png", data, size);
  const auto strokes = fuzz::parse([&] { return io::read_scribbles(path); });
  if (!strokes) return 0;
  for (const io::Stroke& stroke : *strokes) {
    fuzz::check(!stroke.pixels.empty() && stroke.points.empty(), "a scribble stroke must carry pixels only");
    fuzz::check(stroke.type != io::StrokeType::kRecolor, "a scribble stroke cannot be a recolour stroke");
  }
  return 0;
}
