#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "intrinsic/core/color.hpp"
#include "intrinsic/core/image.hpp"

namespace intrinsic::io {

struct ImageInfo {
  int width = 0;
  int height = 0;
  int channels = 0;
  int bits_per_channel = 0;  // 8, 16, 32 (float) or 16 (half)
  bool is_float = false;
  std::string format;        // OpenImageIO's format name: "png", "openexr", "jpeg", "tiff"
  std::vector<std::string> channel_names;
};

// Reads the header only. Throws IoError naming the file when it is missing or unreadable.
ImageInfo read_image_info(const std::filesystem::path& path);

// Reads an image as float. Integer files are scaled to [0, 1] by their type's maximum, then
// decoded to linear by `encoding`; when it is not given, integer files (PNG, JPEG, TIFF) are
// taken as sRGB and float files (EXR, float TIFF) as linear. The 4th channel (alpha), if any,
// is kept as it is. Missing, truncated, corrupt or unsupported files raise IoError naming the file.
ImageF read_image(const std::filesystem::path& path,
                  std::optional<ColorEncoding> encoding = std::nullopt);

// read_image as exactly three colour channels: grey (and grey + alpha) files are replicated
// to RGB, a 4th (alpha) channel is dropped; other channel counts raise IoError naming the file.
ImageF read_rgb(const std::filesystem::path& path, std::optional<ColorEncoding> encoding = std::nullopt);

// The project's one policy for non-finite input: every pixel with a NaN or infinite channel
// becomes black (all channels 0), which the solvers read as a pixel without information.
// Returns how many pixels there were, for the tools to report.
std::int64_t blacken_non_finite(ImageF& image);

// A mask image as one channel of 0 and 1: a pixel is inside (1) when any of its colour
// channels (all but a 4th, alpha) is non-zero.
ImageF read_mask(const std::filesystem::path& path);

// The raw integer values of an 8- or 16-bit file, unscaled (depth maps; 16-bit containers
// holding 8-bit values). Throws IoError for float files.
ImageU16 read_image_u16(const std::filesystem::path& path);

// Depth in metres: 16-bit files are divided by `depth_scale` (TUM: 5000, 7-Scenes: 1000),
// float files are taken as metres. 0 marks invalid pixels; so do non-finite and negative values.
// A file with more than one channel is an IoError naming it. `non_finite`, when given, is set to
// the count of NaN or infinite values read as invalid.
ImageF read_depth(const std::filesystem::path& path, double depth_scale, std::int64_t* non_finite = nullptr);

// Channel names of a plain image of `channels` channels: Y, RGB or RGBA.
std::vector<std::string> default_channel_names(int channels);

// Writes a float EXR (half by default, ZIP compression), atomically. `channel_names` defaults
// to default_channel_names(image.channels()).
void write_exr(const std::filesystem::path& path, const ImageF& image,
               std::vector<std::string> channel_names = {}, bool half = true);

// Writes an 8- or 16-bit PNG of a linear image, encoded by `encoding` (sRGB by default) and
// clamped to [0, 1], atomically. `compression` is zlib's level, 1 (fastest) to 9 (smallest).
void write_png(const std::filesystem::path& path, const ImageF& linear,
               ColorEncoding encoding = ColorEncoding::kSrgb, int bits = 8, int compression = 6);

// Writes raw 16-bit values (depth maps), atomically.
void write_png_u16(const std::filesystem::path& path, const ImageU16& image);

// Depth in metres to a 16-bit PNG: round(z * depth_scale); 0 (and values that do not fit)
// stay 0 = invalid.
void write_depth_png(const std::filesystem::path& path, const ImageF& depth_metres, double depth_scale);

// Whether the path has an image extension this library reads: .png .jpg .jpeg .exr .tif .tiff
// (case-insensitive).
bool is_image_file(const std::filesystem::path& path);

}  // namespace intrinsic::io
