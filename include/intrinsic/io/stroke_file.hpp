#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace intrinsic::io {

// The user constraints of Meka et al. 2017, section 5.
enum class StrokeType {
  kConstantShading,      // shading is constant under the stroke
  kConstantReflectance,  // reflectance is constant under the stroke
  kRecolor,              // reflectance is set to `color`
};

std::string to_string(StrokeType type);                 // "constant_shading", ...
std::optional<StrokeType> parse_stroke_type(const std::string& name);

// One stroke as drawn on an image: a polyline swept by a disc of radius `radius_px`, plus
// explicit pixels (strokes read from a scribble mask carry their pixels instead of a polyline).
// Coordinates are pixels with pixel (x, y)'s centre at integer (x, y), x right, y down.
struct Stroke {
  StrokeType type = StrokeType::kConstantShading;
  Eigen::Vector3f color = Eigen::Vector3f::Zero();  // linear RGB in [0, 1], recolour strokes only
  float radius_px = 5.0f;      // > 0; applies to `points` only, `pixels` are taken as they are
  bool fill = false;           // propagate over the connected surface (flood fill)
  std::optional<int> frame;    // the video frame it was drawn on (>= 0); absent for single images
  std::vector<Eigen::Vector2f> points;  // polyline in pixel coordinates
  std::vector<Eigen::Vector2i> pixels;  // explicit pixels (x, y >= 0)
  // A stroke has at least one point or pixel.
};

// The JSON stroke file documented in docs/strokes.md. Throws ParseError naming the file and
// the offending stroke/field ("strokes[2].radius_px: ..."), or the line of a JSON syntax
// error; IoError when the file cannot be read.
std::vector<Stroke> read_strokes(const std::filesystem::path& path);
// Writes the same format, atomically (one stroke a line). Throws InvalidArgument naming the
// stroke and field of a stroke that read_strokes would reject.
void write_strokes(const std::filesystem::path& path, const std::vector<Stroke>& strokes);

// A scribble mask PNG (docs/strokes.md): red pixels (R >= 128, G < 128, B < 128) are
// constant-shading strokes, green pixels (G >= 128, R < 128, B < 128) constant-reflectance
// strokes; every 8-connected region of one kind becomes one stroke carrying its pixels (in
// raster order; strokes in the raster order of their first pixel; other fields at their
// defaults). Dark (all channels < 128) or transparent (alpha < 128) pixels are no stroke; any
// other colour is a ParseError naming the file and pixel. 16-bit files use the same
// thresholds scaled by 257; grey files are read as R = G = B.
std::vector<Stroke> read_scribbles(const std::filesystem::path& path);

}  // namespace intrinsic::io
