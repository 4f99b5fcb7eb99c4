#pragma once

#include <algorithm>
#include <cmath>
#include <string_view>

#include <Eigen/Core>

#include "intrinsic/core/image.hpp"

namespace intrinsic {

// The floor of the log domain: log values are log(max(x, kLogEpsilon)). 1e-4 lies below the
// darkest non-zero 8-bit sRGB value (1/255 decodes to 3.0e-4), so every real 8-bit level keeps
// its own log value while black pixels stay finite.
inline constexpr float kLogEpsilon = 1e-4f;

// The IEC 61966-2-1 sRGB transfer function and its inverse, on [0, 1] (values outside are
// clamped to it).
float srgb_to_linear(float encoded);
float linear_to_srgb(float linear);

// A pure power-law gamma, as photo collections assume (gamma 2.2): linear = encoded^gamma.
float gamma_to_linear(float encoded, float gamma);
float linear_to_gamma(float linear, float gamma);

// How the values of an image file map to linear radiance.
enum class ColorEncoding {
  kLinear,   // values are linear already (EXR)
  kSrgb,     // sRGB transfer function
  kGamma22,  // power law, gamma 2.2
};

// The names the tools, options and file metadata use: "linear", "srgb", "gamma2.2".
std::string_view to_string(ColorEncoding encoding);
// The encoding of that name; InvalidArgument for any other name.
ColorEncoding parse_color_encoding(std::string_view name);

// Applied to every channel except a 4th (alpha) channel.
void decode_to_linear(ImageF& image, ColorEncoding encoding);
void encode_from_linear(ImageF& image, ColorEncoding encoding);

inline float safe_log(float x) { return std::log(std::max(x, kLogEpsilon)); }

// Element-wise log with the kLogEpsilon floor, and its inverse.
ImageF log_image(const ImageF& linear);
ImageF exp_image(const ImageF& log_values);

// Rec. 709 luminance of a linear RGB value.
inline float luminance(const Eigen::Vector3f& rgb) {
  return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
}

// Chromaticity rgb / (r + g + b): the colour with intensity divided out. Black (sum below
// 3·kLogEpsilon) maps to the neutral (1/3, 1/3, 1/3).
Eigen::Vector3f chromaticity(const Eigen::Vector3f& rgb);
ImageF chromaticity_image(const ImageF& rgb);

// A 3-channel image's per-pixel mean of its channels (1 channel out).
ImageF channel_mean(const ImageF& image);

}  // namespace intrinsic
