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
  // Written as string attributes "intrinsic:<key>"; the writer adds "intrinsic:version".
  std::map<std::string, std::string> metadata;

  // Throws InvalidArgument naming the layer whose size or channel count is wrong.
  void validate() const;
};

// One EXR, half float, ZIP compression, channels R,G,B (input), albedo.R/G/B,
// shading.R/G/B (grey shading written to all three), stroke.id and mask.Y when present,
// written atomically.
void write_layers(const std::filesystem::path& path, const IntrinsicLayers& layers);

// Reads a file written by write_layers (or any EXR with those channel names, found by name).
// Shading comes back with 3 channels; stroke_id and mask are empty when absent.
// Throws ParseError naming the file when a required channel is missing.
IntrinsicLayers read_layers(const std::filesystem::path& path);

// sRGB PNG previews for people, beside `stem`: <stem>.albedo.png, <stem>.shading.png (shading
// divided by its 99th percentile so it is visible), <stem>.input.png. Returns the paths written.
std::vector<std::filesystem::path> write_previews(const std::filesystem::path& stem,
                                                  const IntrinsicLayers& layers);

}  // namespace intrinsic::io
