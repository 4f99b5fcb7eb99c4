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
struct Stroke {
  StrokeType type = StrokeType::kConstantShading;
  Eigen::Vector3f color = Eigen::Vector3f::Zero();  // linear RGB, recolour strokes only
  float radius_px = 5.0f;
  bool fill = false;           // propagate over the connected surface (flood fill)
  std::optional<int> frame;    // the video frame it was drawn on; absent for single images
  std::vector<Eigen::Vector2f> points;  // polyline in pixel coordinates
  std::vector<Eigen::Vector2i> pixels;  // explicit pixels
};

// The JSON stroke file documented in docs/strokes.md. Throws ParseError naming the file and
// the offending stroke/field.
std::vector<Stroke> read_strokes(const std::filesystem::path& path);
void write_strokes(const std::filesystem::path& path, const std::vector<Stroke>& strokes);

// A scribble mask PNG (docs/strokes.md): red pixels (R >= 128, G < 128, B < 128) are
// constant-shading strokes, green pixels (G >= 128, R < 128, B < 128) constant-reflectance
// strokes; every 8-connected region of one kind becomes one stroke carrying its pixels.
// Dark (all channels < 128) or transparent pixels are no stroke; any other colour is a
// ParseError naming the file and pixel.
std::vector<Stroke> read_scribbles(const std::filesystem::path& path);

}  // namespace intrinsic::io
