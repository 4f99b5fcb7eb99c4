// read_strokes on arbitrary bytes as a stroke JSON file (docs/strokes.md).

#include <cmath>

#include "fuzz_support.hpp"
#include "intrinsic/io/stroke_file.hpp"

using namespace intrinsic;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = fuzz::input_file("strokes.json", data, size);
  const auto strokes = fuzz::parse([&] { return io::read_strokes(path); });
  if (!strokes) return 0;
  // A few of the rules of docs/strokes.md that every stroke read must meet.
  for (const io::Stroke& stroke : *strokes) {
    fuzz::check(!stroke.points.empty() || !stroke.pixels.empty(), "read_strokes returned a stroke without points");
    fuzz::check(std::isfinite(stroke.radius_px) && stroke.radius_px > 0.0f, "read_strokes returned a bad radius");
    fuzz::check(!stroke.frame || *stroke.frame >= 0, "read_strokes returned a negative frame");
  }
  return 0;
}
