#include "intrinsic/core/color.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic {

float srgb_to_linear(float encoded) {
  const float v = std::clamp(encoded, 0.0f, 1.0f);
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float linear) {
  const float v = std::clamp(linear, 0.0f, 1.0f);
  return v <= 0.0031308f ? v * 12.92f : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

float gamma_to_linear(float encoded, float gamma) {
  return std::pow(std::clamp(encoded, 0.0f, 1.0f), gamma);
}

float linear_to_gamma(float linear, float gamma) {
  return std::pow(std::clamp(linear, 0.0f, 1.0f), 1.0f / gamma);
}

namespace {

template <typename F>
void apply_to_color_channels(ImageF& image, F&& f) {
  const int color_channels = std::min(image.channels(), 3);
  for (std::size_t i = 0; i < image.pixel_count(); ++i) {
    float* p = image.data() + i * image.channels();
    for (int c = 0; c < color_channels; ++c) p[c] = f(p[c]);
  }
}

}  // namespace

std::string_view to_string(ColorEncoding encoding) {
  switch (encoding) {
    case ColorEncoding::kLinear: return "linear";
    case ColorEncoding::kSrgb: return "srgb";
    case ColorEncoding::kGamma22: return "gamma2.2";
  }
  throw InvalidArgument("to_string: unknown ColorEncoding");
}

ColorEncoding parse_color_encoding(std::string_view name) {
  for (const ColorEncoding encoding : {ColorEncoding::kLinear, ColorEncoding::kSrgb, ColorEncoding::kGamma22})
    if (name == to_string(encoding)) return encoding;
  throw InvalidArgument("unknown colour encoding '" + std::string(name) + "': expected linear, srgb or gamma2.2");
}

void decode_to_linear(ImageF& image, ColorEncoding encoding) {
  switch (encoding) {
    case ColorEncoding::kLinear: return;
    case ColorEncoding::kSrgb: apply_to_color_channels(image, srgb_to_linear); return;
    case ColorEncoding::kGamma22:
      apply_to_color_channels(image, [](float v) { return gamma_to_linear(v, 2.2f); });
      return;
  }
}

void encode_from_linear(ImageF& image, ColorEncoding encoding) {
  switch (encoding) {
    case ColorEncoding::kLinear: return;
    case ColorEncoding::kSrgb: apply_to_color_channels(image, linear_to_srgb); return;
    case ColorEncoding::kGamma22:
      apply_to_color_channels(image, [](float v) { return linear_to_gamma(v, 2.2f); });
      return;
  }
}

ImageF log_image(const ImageF& linear) {
  ImageF out(linear.width(), linear.height(), linear.channels());
  std::transform(linear.values().begin(), linear.values().end(), out.values().begin(), safe_log);
  return out;
}

ImageF exp_image(const ImageF& log_values) {
  ImageF out(log_values.width(), log_values.height(), log_values.channels());
  std::transform(log_values.values().begin(), log_values.values().end(), out.values().begin(),
                 [](float v) { return std::exp(v); });
  return out;
}

Eigen::Vector3f chromaticity(const Eigen::Vector3f& rgb) {
  const Eigen::Vector3f positive = rgb.cwiseMax(0.0f);
  const float sum = positive.sum();
  if (sum < 3.0f * kLogEpsilon) return Eigen::Vector3f::Constant(1.0f / 3.0f);
  return positive / sum;
}

ImageF chromaticity_image(const ImageF& rgb) {
  require(rgb.channels() >= 3, "chromaticity_image: needs 3 channels");
  ImageF out(rgb.width(), rgb.height(), 3);
  for (std::size_t i = 0; i < rgb.pixel_count(); ++i) {
    const float* p = rgb.data() + i * rgb.channels();
    Eigen::Map<Eigen::Vector3f>(out.data() + 3 * i) = chromaticity({p[0], p[1], p[2]});
  }
  return out;
}

ImageF channel_mean(const ImageF& image) {
  ImageF out(image.width(), image.height(), 1);
  const int n = image.channels();
  for (std::size_t i = 0; i < image.pixel_count(); ++i) {
    float sum = 0.0f;
    for (int c = 0; c < n; ++c) sum += image.data()[i * n + c];
    out.data()[i] = sum / static_cast<float>(n);
  }
  return out;
}

}  // namespace intrinsic
