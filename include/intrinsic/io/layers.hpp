#pragma once

#include <filesystem>
#include <map>
#include <vector>
#include <string>

#include "intrinsic/core/image.hpp"

namespace intrinsic::io {

// The layers of one decomposed frame or photo, as the EXR output stores them.
// image = albedo ⊙ shading per pixel and channel (grey shading broadcast to RGB).
struct IntrinsicLayers {
  ImageF input;      // linear RGB, 3 channels
  ImageF albedo;     // linear RGB, 3 channels
  ImageF shading;    // 1 channel (grey) or 3 channels (RGB illumination)
  ImageU8 stroke_id; // optional: 0 = no stroke, else the stroke's id; empty when absent
  ImageF mask;       // optional: 1 channel, 1 = pixel solved, 0 = excluded; empty when absent
  // Written as string attributes "intrinsic:<key>"; the writer adds "intrinsic:version" (the
  // library version that wrote the file), replacing any caller key "version".
  std::map<std::string, std::string> metadata;

  // Throws InvalidArgument naming the layer whose size or channel count is wrong, the layer
  // and pixel of a value that half float cannot hold (NaN, ±Inf, or |v| > 65504, which half
  // would turn into ±Inf), or an empty metadata key. A valid set never puts a non-finite
  // value into a file.
  void validate() const;
};

// One EXR, half float, ZIP compression, channels R,G,B (input), albedo.R/G/B,
// shading.R/G/B (grey shading written to all three), stroke.id and mask.Y when present,
// written atomically. Stroke ids 0-255 are exact in half. Calls validate() first, so invalid
// layers (non-finite values included) throw InvalidArgument naming the file and layer and
// leave no file behind.
void write_layers(const std::filesystem::path& path, const IntrinsicLayers& layers);

// Reads a file written by write_layers (or any EXR with those channel names, found by name,
// in any order). Shading comes back with 3 channels; stroke_id and mask are empty when absent.
// Every "intrinsic:<key>" string attribute comes back as metadata[key], "version" included.
// Throws ParseError naming the file when a required channel is missing, a value is not
// finite, or a stroke.id is not an integer in 0-255; IoError when the file cannot be read.
IntrinsicLayers read_layers(const std::filesystem::path& path);

// The shading as previews show it: divided by its 99th percentile p, the value of rank
// floor(0.99 · (n − 1)) (0-based) among the n per-pixel channel maxima, over the pixels with
// mask > 0.5 when a mask is present, so that once clamped to [0, 1] at most 1% of pixels
// saturate. Unscaled when no pixel counts or p is not > 0.
ImageF preview_shading(const IntrinsicLayers& layers);

// The zlib level of preview PNGs: the fastest. Previews are for looking at, written once per
// decomposed image, and at the default level (6) they took more time than the solve.
inline constexpr int kPreviewCompression = 1;

// sRGB PNGs (8-bit) for people, beside `stem` (its name extended, not replaced):
// <stem>.input.png, <stem>.albedo.png, <stem>.shading.png: input and albedo as they are and
// preview_shading, clamped to [0, 1], at kPreviewCompression. Returns the paths written, in
// that order.
std::vector<std::filesystem::path> write_previews(const std::filesystem::path& stem,
                                                  const IntrinsicLayers& layers);

}  // namespace intrinsic::io
