#include "intrinsic/io/layers.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>

#include "intrinsic/core/error.hpp"
#include "decoded_size.hpp"
#include "intrinsic/core/statistics.hpp"
#include "intrinsic/core/version.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/image_io.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kAttributePrefix = "intrinsic:";
// The largest finite half; anything larger in magnitude is stored as ±Inf.
constexpr float kHalfMax = 65504.0f;

constexpr std::array<const char*, 3> kInputChannels = {"R", "G", "B"};
constexpr std::array<const char*, 3> kAlbedoChannels = {"albedo.R", "albedo.G", "albedo.B"};
constexpr std::array<const char*, 3> kShadingChannels = {"shading.R", "shading.G", "shading.B"};
constexpr const char* kStrokeChannel = "stroke.id";
constexpr const char* kMaskChannel = "mask.Y";

std::string shape_of(int width, int height, int channels) {
  return std::to_string(width) + "x" + std::to_string(height) + " with " +
         std::to_string(channels) + (channels == 1 ? " channel" : " channels");
}

template <typename T>
void require_shape(const Image<T>& image, const char* layer, int width, int height,
                   std::initializer_list<int> channels) {
  const bool channels_ok =
      std::find(channels.begin(), channels.end(), image.channels()) != channels.end();
  if (image.same_size(width, height) && channels_ok) return;
  std::string expected;
  for (int c : channels) expected += (expected.empty() ? "" : " or ") + std::to_string(c);
  throw InvalidArgument("IntrinsicLayers." + std::string(layer) + ": is " +
                        shape_of(image.width(), image.height(), image.channels()) + ", expected " +
                        std::to_string(width) + "x" + std::to_string(height) + " with " + expected +
                        " channels");
}

void require_half_range(const ImageF& image, const char* layer) {
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x)
      for (int c = 0; c < image.channels(); ++c) {
        const float v = image(x, y, c);
        if (std::isfinite(v) && std::abs(v) <= kHalfMax) continue;
        throw InvalidArgument("IntrinsicLayers." + std::string(layer) + ": pixel (" +
                              std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                              std::to_string(c) + " is " + std::to_string(v) +
                              ", which half float cannot hold (finite, |v| <= 65504)");
      }
}

// validate(), with the file the layers were meant for named in the error.
void validate_for(const fs::path& path, const IntrinsicLayers& layers) {
  try {
    layers.validate();
  } catch (const InvalidArgument& error) {
    throw InvalidArgument(path.string() + ": " + error.what());
  }
}

}  // namespace

void IntrinsicLayers::validate() const {
  if (input.empty() || input.channels() != 3)
    throw InvalidArgument("IntrinsicLayers.input: must be a non-empty 3-channel image, is " +
                          shape_of(input.width(), input.height(), input.channels()));
  const int w = input.width();
  const int h = input.height();
  require_shape(albedo, "albedo", w, h, {3});
  require_shape(shading, "shading", w, h, {1, 3});
  if (!stroke_id.empty()) require_shape(stroke_id, "stroke_id", w, h, {1});
  if (!mask.empty()) require_shape(mask, "mask", w, h, {1});
  require_half_range(input, "input");
  require_half_range(albedo, "albedo");
  require_half_range(shading, "shading");
  if (!mask.empty()) require_half_range(mask, "mask");
  for (const auto& [key, value] : metadata)
    if (key.empty()) throw InvalidArgument("IntrinsicLayers.metadata: keys must not be empty");
}

void write_layers(const fs::path& path, const IntrinsicLayers& layers) {
  validate_for(path, layers);
  std::vector<std::string> names(kInputChannels.begin(), kInputChannels.end());
  names.insert(names.end(), kAlbedoChannels.begin(), kAlbedoChannels.end());
  names.insert(names.end(), kShadingChannels.begin(), kShadingChannels.end());
  const bool has_strokes = !layers.stroke_id.empty();
  const bool has_mask = !layers.mask.empty();
  if (has_strokes) names.emplace_back(kStrokeChannel);
  if (has_mask) names.emplace_back(kMaskChannel);

  const int w = layers.input.width();
  const int h = layers.input.height();
  const int nc = static_cast<int>(names.size());
  const bool grey = layers.shading.channels() == 1;
  ImageF pixels(w, h, nc);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = pixels.pixel(x, y);
      for (int c = 0; c < 3; ++c) {
        p[c] = layers.input(x, y, c);
        p[3 + c] = layers.albedo(x, y, c);
        p[6 + c] = layers.shading(x, y, grey ? 0 : c);
      }
      int next = 9;
      if (has_strokes) p[next++] = static_cast<float>(layers.stroke_id(x, y));
      if (has_mask) p[next] = layers.mask(x, y);
    }

  OIIO::ImageSpec spec(w, h, nc, OIIO::TypeDesc::HALF);
  spec.channelnames = names;
  spec.attribute("compression", "zip:1");
  for (const auto& [key, value] : layers.metadata)
    if (key != "version") spec.attribute(std::string(kAttributePrefix) + key, value);
  spec.attribute(std::string(kAttributePrefix) + "version", kVersionString);

  // Encoded in memory and written by write_text_atomically, which checks every byte (the EXR
  // writer loses the error of its last buffered write on close: a full disk left a short file).
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput memory(bytes);
  auto output = OIIO::ImageOutput::create(path.string());
  if (!output)
    throw IoError(path.string() + ": cannot create an EXR writer: " + OIIO::geterror());
  if (!output->set_ioproxy(&memory) || !output->open(path.string(), spec) ||
      !output->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) || !output->close())
    throw IoError(path.string() + ": cannot write layers: " + output->geterror());
  write_text_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

IntrinsicLayers read_layers(const fs::path& path) {
  if (!fs::is_regular_file(path)) throw IoError(path.string() + ": no such file");
  check_exr_header(path);
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) throw IoError(path.string() + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0) throw ParseError(path.string(), "image has no pixels");
  check_decoded_size(path, spec, sizeof(float));
  ImageF all(spec.width, spec.height, spec.nchannels);
  if (!read_all_pixels(*input, OIIO::TypeDesc::FLOAT, all.data()) ||
      input->has_error())
    throw IoError(path.string() + ": cannot decode image: " + input->geterror());
  input->close();

  auto channel = [&](const char* name, bool required) {
    const int index = spec.channelindex(name);
    if (index < 0 && required)
      throw ParseError(path.string(), std::string("missing channel '") + name + "'");
    return index;
  };
  auto check_finite = [&](const char* name, float v, int x, int y) {
    if (!std::isfinite(v))
      throw ParseError(path.string(), std::string("channel '") + name + "' pixel (" +
                                          std::to_string(x) + ", " + std::to_string(y) +
                                          ") is not finite");
  };
  auto read_rgb = [&](const std::array<const char*, 3>& names) {
    const std::array<int, 3> index = {channel(names[0], true), channel(names[1], true),
                                      channel(names[2], true)};
    ImageF out(spec.width, spec.height, 3);
    for (int y = 0; y < spec.height; ++y)
      for (int x = 0; x < spec.width; ++x)
        for (int c = 0; c < 3; ++c) {
          out(x, y, c) = all(x, y, index[c]);
          check_finite(names[c], out(x, y, c), x, y);
        }
    return out;
  };

  IntrinsicLayers layers;
  layers.input = read_rgb(kInputChannels);
  layers.albedo = read_rgb(kAlbedoChannels);
  layers.shading = read_rgb(kShadingChannels);
  if (const int index = channel(kStrokeChannel, false); index >= 0) {
    layers.stroke_id = ImageU8(spec.width, spec.height, 1);
    for (int y = 0; y < spec.height; ++y)
      for (int x = 0; x < spec.width; ++x) {
        const float v = all(x, y, index);
        if (!(v >= 0.0f && v <= 255.0f && v == std::round(v)))
          throw ParseError(path.string(), "channel 'stroke.id' pixel (" + std::to_string(x) + ", " +
                                              std::to_string(y) + ") is " + std::to_string(v) +
                                              ", not an integer in 0-255");
        layers.stroke_id(x, y) = static_cast<std::uint8_t>(v);
      }
  }
  if (const int index = channel(kMaskChannel, false); index >= 0) {
    layers.mask = ImageF(spec.width, spec.height, 1);
    for (int y = 0; y < spec.height; ++y)
      for (int x = 0; x < spec.width; ++x) {
        layers.mask(x, y) = all(x, y, index);
        check_finite(kMaskChannel, layers.mask(x, y), x, y);
      }
  }
  for (const OIIO::ParamValue& attribute : spec.extra_attribs) {
    const std::string name = attribute.name().string();
    if (attribute.type() == OIIO::TypeString && name.starts_with(kAttributePrefix))
      layers.metadata[name.substr(kAttributePrefix.size())] = attribute.get_ustring().string();
  }
  return layers;
}

ImageF preview_shading(const IntrinsicLayers& layers) {
  // Per-pixel channel maxima of the shading over the counted pixels.
  std::vector<float> maxima;
  maxima.reserve(layers.shading.pixel_count());
  for (int y = 0; y < layers.shading.height(); ++y)
    for (int x = 0; x < layers.shading.width(); ++x) {
      if (!layers.mask.empty() && !(layers.mask(x, y) > 0.5f)) continue;
      const float* p = layers.shading.pixel(x, y);
      maxima.push_back(*std::max_element(p, p + layers.shading.channels()));
    }
  ImageF shading = layers.shading;
  const float p99 = percentile_in_place(maxima, 0.99);  // 0 when no pixel counts
  if (p99 > 0.0f)
    for (float& v : shading.values()) v /= p99;
  return shading;
}

std::vector<fs::path> write_previews(const fs::path& stem, const IntrinsicLayers& layers) {
  validate_for(stem, layers);
  const auto named = [&](const char* suffix) { return fs::path(stem.string() + suffix); };
  const std::vector<fs::path> paths = {named(".input.png"), named(".albedo.png"),
                                       named(".shading.png")};
  write_png(paths[0], layers.input, ColorEncoding::kSrgb, 8, kPreviewCompression);
  write_png(paths[1], layers.albedo, ColorEncoding::kSrgb, 8, kPreviewCompression);
  write_png(paths[2], preview_shading(layers), ColorEncoding::kSrgb, 8, kPreviewCompression);
  return paths;
}

}  // namespace intrinsic::io
