// read_scribbles on a scribble mask PNG (docs/strokes.md). An input that starts with the PNG
// signature is the file itself. libpng rejects almost every mutation of a PNG, whose chunks
// carry checksums, so any other input describes a mask that the library's write_png encodes:
// bytes 0-3 the width (1-16), height (1-16), channels (1-4) and bit depth (even: 8, odd: 16),
// then one byte per value (0-255, scaled to the bit depth), row by row, missing values 0.

#include <cstring>

#include "fuzz_support.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "openimageio_options.hpp"

using namespace intrinsic;

namespace {

fuzz::fs::path mask_file(const std::uint8_t* data, std::size_t size) {
  constexpr unsigned char kSignature[] = {0x89, 'P', 'N', 'G'};
  if (size >= sizeof kSignature && std::memcmp(data, kSignature, sizeof kSignature) == 0)
    return fuzz::input_file("scribbles.png", data, size);
  const auto byte = [&](std::size_t i) { return i < size ? data[i] : std::uint8_t{0}; };
  ImageF mask(1 + byte(0) % 16, 1 + byte(1) % 16, 1 + byte(2) % 4);
  for (std::size_t i = 0; i < mask.size(); ++i) mask.data()[i] = static_cast<float>(byte(4 + i)) / 255.0f;
  const fuzz::fs::path path = fuzz::scratch_dir() / "scribbles.png";
  // Renamed onto no file: ext4 flushes a file renamed onto another, a wait for the disk a run.
  fuzz::fs::remove(path);
  io::write_png(path, mask, ColorEncoding::kLinear, byte(3) % 2 == 0 ? 8 : 16);
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool configured = (fuzz::configure_openimageio(), true);
  (void)configured;
  const auto path = mask_file(data, size);
  const auto strokes = fuzz::parse([&] { return io::read_scribbles(path); });
  if (!strokes) return 0;
  for (const io::Stroke& stroke : *strokes) {
    fuzz::check(!stroke.pixels.empty() && stroke.points.empty(), "a scribble stroke must carry pixels only");
    fuzz::check(stroke.type != io::StrokeType::kRecolor, "a scribble stroke cannot be a recolour stroke");
  }
  return 0;
}
