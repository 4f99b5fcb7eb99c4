#include "intrinsic/io/image_io.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string>

#include "intrinsic/core/error.hpp"
#include "decoded_size.hpp"
#include "intrinsic/io/atomic_file.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

std::unique_ptr<OIIO::ImageInput> open_input(const fs::path& path) {
  if (!fs::exists(path)) throw IoError(path.string() + ": no such file");
  if (!fs::is_regular_file(path)) throw IoError(path.string() + ": not a regular file");
  // Colour as stored: OpenImageIO would otherwise premultiply PNG/TIFF colour by alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  check_exr_header(path);
  auto input = OIIO::ImageInput::open(path.string(), &config);
  if (!input) throw IoError(path.string() + ": cannot read image: " + OIIO::geterror());
  return input;
}

// Reads the first subimage's pixels converted to `type`.
template <typename T>
Image<T> read_pixels(const fs::path& path, OIIO::TypeDesc type) {
  auto input = open_input(path);
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw IoError(path.string() + ": image has no pixels");
  check_decoded_size(path, spec, sizeof(T));
  Image<T> image(spec.width, spec.height, spec.nchannels);
  const bool ok = read_all_pixels(*input, type, image.data());
  // Decoders report truncation and corruption through the error state even where they return
  // partial pixels.
  const std::string error = input->geterror();
  if (!ok || !error.empty())
    throw IoError(path.string() + ": cannot decode image: " + (error.empty() ? "read failed" : error));
  input->close();
  return image;
}

void write_pixels(const fs::path& path, OIIO::ImageSpec spec, OIIO::TypeDesc source_type,
                  const void* pixels) {
  // The pixels are stored as they are; OpenImageIO would otherwise divide PNG colour by alpha.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  // Encoded in memory, then written by write_text_atomically, which checks every byte: the
  // writers lose the error of the last buffered write when they close a file, so that a full
  // disk or `ulimit -f` left a short file in place of the image.
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput memory(bytes);
  auto output = OIIO::ImageOutput::create(path.string());  // the format from the extension
  if (!output) throw IoError(path.string() + ": unsupported image format: " + OIIO::geterror());
  if (!output->set_ioproxy(&memory) || !output->open(path.string(), spec) ||
      !output->write_image(source_type, pixels) || !output->close())
    throw IoError(path.string() + ": cannot write image: " + output->geterror());
  write_text_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace

bool read_all_pixels(OIIO::ImageInput& input, OIIO::TypeDesc type, void* data) {
  const OIIO::ImageSpec& spec = input.spec();
  if (spec.tile_width > 0) return input.read_image(0, 0, 0, spec.nchannels, type, data);
  const std::size_t row_bytes = static_cast<std::size_t>(spec.width) * spec.nchannels * type.size();
  auto* rows = static_cast<unsigned char*>(data);
  for (int y = 0; y < spec.height; ++y)
    if (!input.read_scanline(spec.y + y, spec.z, type, rows + static_cast<std::size_t>(y) * row_bytes)) return false;
  return true;
}

namespace {

// Whether decoding a file of `file_size` bytes can need `bytes`: deflate (PNG, ZIP-compressed
// EXR) expands at most ~1032:1, and up to 256 MiB is allowed whatever the file size.
bool fits_the_file(double bytes, std::uintmax_t file_size) {
  return bytes <= 256.0 * 1024 * 1024 || bytes <= 4096.0 * static_cast<double>(file_size);
}

}  // namespace

void check_decoded_size(const fs::path& path, const OIIO::ImageSpec& spec, std::size_t value_size) {
  const double bytes =
      static_cast<double>(spec.width) * spec.height * spec.nchannels * static_cast<double>(value_size);
  std::error_code error;
  const auto file_size = fs::file_size(path, error);
  if (!fits_the_file(bytes, error ? 0 : file_size))
    throw IoError(path.string() + ": the header declares " + std::to_string(spec.width) + "x" +
                  std::to_string(spec.height) + " pixels of " + std::to_string(spec.nchannels) +
                  " channels, far more than the file can hold (corrupt or truncated)");
}

namespace {

// The value size of each fixed-size attribute type of the OpenEXR file format. OpenEXR reads
// such a value by its type, whatever size the file declares, and the variable ones (string,
// stringvector, floatvector, unknown types) by the declared size.
std::optional<std::int64_t> fixed_value_size(const std::string& type) {
  static const std::map<std::string, std::int64_t> sizes = {
      {"box2i", 16},  {"box2f", 16},   {"chromaticities", 32}, {"compression", 1}, {"double", 8},
      {"envmap", 1},  {"float", 4},    {"int", 4},             {"keycode", 28},    {"lineOrder", 1},
      {"m33f", 36},   {"m33d", 72},    {"m44f", 64},           {"m44d", 128},      {"rational", 8},
      {"tiledesc", 9}, {"timecode", 8}, {"v2i", 8},            {"v2f", 8},         {"v2d", 16},
      {"v3i", 12},    {"v3f", 12},     {"v3d", 24},            {"deepImageState", 1}};
  const auto it = sizes.find(type);
  return it == sizes.end() ? std::nullopt : std::optional<std::int64_t>(it->second);
}

}  // namespace

void check_exr_header(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code error;
  const auto file_size = static_cast<std::int64_t>(fs::file_size(path, error));
  char magic[4] = {};
  if (error || !in.read(magic, 4) || std::memcmp(magic, "\x76\x2f\x31\x01", 4) != 0) return;  // not EXR
  const auto fail = [&](const std::string& what) {
    throw IoError(path.string() + ": corrupt or truncated EXR header: " + what);
  };
  const auto read_u32 = [&](const std::string& where) {
    std::uint32_t value = 0;
    if (!in.read(reinterpret_cast<char*>(&value), 4)) fail("ends within " + where);
    return value;
  };
  // A NUL-terminated name of at most 255 characters (the long-names limit), "" at a list's end.
  const auto read_name = [&](const std::string& what) {
    std::string name;
    for (char c; in.get(c) && c != '\0';)
      if ((name += c).size() > 255) fail(what + " longer than 255 characters");
    if (!in) fail("ends within " + what);
    return name;
  };
  const auto position = [&] { return static_cast<std::int64_t>(in.tellg()); };
  // What OpenEXR's decompressor allocates when it opens a part: a chunk of rows of the data
  // window's width (zip: 16 rows, piz and b44: 32, dwab: 256), whatever the file holds.
  struct Part {
    std::int64_t width = 0, pixel_bytes = 0;
    unsigned compression = 0;
    std::int64_t chunk_bytes() const {
      static constexpr std::int64_t kRows[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
      return width * pixel_bytes * (compression < std::size(kRows) ? kRows[compression] : 256);
    }
  } part;
  // The bytes OpenEXR reads for one value, which must be what the header declares: reading by
  // type, it would otherwise go on at another position than the declared size says.
  const auto check_value = [&](const std::string& name, const std::string& type, std::int64_t size) {
    const std::string attribute = "attribute '" + name + "' (" + type + ")";
    const std::int64_t start = position(), left = file_size - start;
    if (size < 0 || size > left)
      fail(attribute + " declares " + std::to_string(size) + " bytes, " + std::to_string(left) + " follow");
    if (type == "chlist") {
      while (!read_name("a channel name of " + attribute).empty()) {
        const std::uint32_t pixel_type = read_u32(attribute);  // UINT, HALF, FLOAT
        part.pixel_bytes += pixel_type == 1 ? 2 : 4;
        in.seekg(12, std::ios::cur);
      }
      if (!in || position() - start != size) fail(attribute + ": the channel list does not fill its declared size");
      return;
    }
    if (name == "dataWindow" && type == "box2i" && size == 16) {
      const auto x_min = static_cast<std::int32_t>(read_u32(attribute));
      in.seekg(4, std::ios::cur);
      const auto x_max = static_cast<std::int32_t>(read_u32(attribute));
      part.width = static_cast<std::int64_t>(x_max) - x_min + 1;
      in.seekg(start);
    }
    if (name == "compression" && type == "compression" && size == 1) {
      char compression = 0;
      in.get(compression);
      part.compression = static_cast<unsigned char>(compression);
      in.seekg(start);
    }
    std::int64_t expected = size;
    if (const auto fixed = fixed_value_size(type)) expected = *fixed;
    if (type == "preview") {
      const std::uint64_t width = read_u32(attribute), height = read_u32(attribute);
      expected = static_cast<std::int64_t>(std::min<std::uint64_t>(8 + 4 * width * height, 1ull << 62));
      in.seekg(start);
    }
    if (expected != size)
      fail(attribute + " declares " + std::to_string(size) + " bytes, its value has " + std::to_string(expected));
    in.seekg(size, std::ios::cur);
  };
  const bool multipart = (read_u32("the version field") & 0x1000u) != 0;  // "" ends the headers
  for (int header = 0;; ++header) {
    std::string name = read_name("an attribute name");
    if (name.empty() && (!multipart || header > 0)) break;
    for (; !name.empty(); name = read_name("an attribute name")) {
      const std::string type = read_name("the type of attribute '" + name + "'");
      const auto size = static_cast<std::int32_t>(read_u32("the size of attribute '" + name + "'"));
      check_value(name, type, size);
    }
    if (const std::int64_t bytes = part.chunk_bytes(); !fits_the_file(static_cast<double>(bytes), file_size))
      fail("a data window " + std::to_string(part.width) + " pixels wide makes chunks of " + std::to_string(bytes) +
           " bytes, far more than the file can hold");
    part = {};
    if (!multipart) break;
  }
}

ImageInfo read_image_info(const fs::path& path) {
  auto input = open_input(path);
  const OIIO::ImageSpec& spec = input->spec();
  ImageInfo info;
  info.width = spec.width;
  info.height = spec.height;
  info.channels = spec.nchannels;
  info.is_float = spec.format.is_floating_point();
  info.bits_per_channel = static_cast<int>(spec.format.size() * 8);
  info.format = input->format_name();
  info.channel_names.assign(spec.channelnames.begin(), spec.channelnames.end());
  return info;
}

ImageF read_image(const fs::path& path, std::optional<ColorEncoding> encoding) {
  const bool is_float = read_image_info(path).is_float;
  ImageF image = read_pixels<float>(path, OIIO::TypeDesc::FLOAT);
  decode_to_linear(image, encoding.value_or(is_float ? ColorEncoding::kLinear : ColorEncoding::kSrgb));
  return image;
}

ImageF read_rgb(const fs::path& path, std::optional<ColorEncoding> encoding) {
  const ImageF image = read_image(path, encoding);
  const int n = image.channels();
  if (n == 3) return image;
  if (n < 1 || n > 4) throw IoError(path.string() + ": expected 1 to 4 channels, found " + std::to_string(n));
  ImageF rgb(image.width(), image.height(), 3);
  for (std::size_t k = 0; k < image.pixel_count(); ++k)
    for (int c = 0; c < 3; ++c) rgb.data()[3 * k + c] = image.data()[k * n + (n <= 2 ? 0 : c)];
  return rgb;
}

std::int64_t blacken_non_finite(ImageF& image) {
  std::int64_t count = 0;
  const auto channels = static_cast<std::size_t>(image.channels());
  for (std::size_t i = 0; i < image.pixel_count(); ++i) {
    float* pixel = image.data() + i * channels;
    if (std::all_of(pixel, pixel + channels, [](float v) { return std::isfinite(v); })) continue;
    std::fill(pixel, pixel + channels, 0.0f);
    ++count;
  }
  return count;
}

ImageF read_mask(const fs::path& path) {
  const ImageF image = read_image(path, ColorEncoding::kLinear);
  const int n = image.channels();
  const int color_channels = n == 2 ? 1 : std::min(n, 3);
  ImageF mask(image.width(), image.height(), 1);
  for (std::size_t k = 0; k < image.pixel_count(); ++k) {
    bool inside = false;
    for (int c = 0; c < color_channels; ++c) inside = inside || image.data()[k * n + c] != 0.0f;
    mask.data()[k] = inside ? 1.0f : 0.0f;
  }
  return mask;
}

ImageU16 read_image_u16(const fs::path& path) {
  const ImageInfo info = read_image_info(path);
  if (info.is_float || info.bits_per_channel > 16)
    throw IoError(path.string() + ": expected an 8- or 16-bit integer image, found " +
                  std::to_string(info.bits_per_channel) + (info.is_float ? "-bit float" : "-bit"));
  if (info.bits_per_channel == 16) return read_pixels<std::uint16_t>(path, OIIO::TypeDesc::UINT16);
  const ImageU8 bytes = read_pixels<std::uint8_t>(path, OIIO::TypeDesc::UINT8);
  ImageU16 out(bytes.width(), bytes.height(), bytes.channels());
  std::copy(bytes.values().begin(), bytes.values().end(), out.values().begin());
  return out;
}

ImageF read_depth(const fs::path& path, double depth_scale, std::int64_t* non_finite) {
  require(depth_scale > 0.0, "read_depth: depth_scale must be > 0");
  const ImageInfo info = read_image_info(path);
  // A colour image listed as depth would otherwise pass as the depth of its first channel.
  if (info.channels != 1)
    throw IoError(path.string() + ": a depth image must have one channel, found " + std::to_string(info.channels));
  ImageF depth;
  if (info.is_float) {
    depth = read_pixels<float>(path, OIIO::TypeDesc::FLOAT);
  } else {
    const ImageU16 raw = read_image_u16(path);
    depth = ImageF(raw.width(), raw.height(), raw.channels());
    const float inverse = static_cast<float>(1.0 / depth_scale);
    std::transform(raw.values().begin(), raw.values().end(), depth.values().begin(),
                   [inverse](std::uint16_t v) { return static_cast<float>(v) * inverse; });
  }
  std::int64_t non_finite_values = 0;
  for (float& z : depth.values()) {
    non_finite_values += !std::isfinite(z);
    if (!std::isfinite(z) || z < 0.0f) z = 0.0f;
  }
  if (non_finite) *non_finite = non_finite_values;
  return depth;
}

std::vector<std::string> default_channel_names(int channels) {
  switch (channels) {
    case 1: return {"Y"};
    case 2: return {"Y", "A"};
    case 3: return {"R", "G", "B"};
    case 4: return {"R", "G", "B", "A"};
    default: {
      std::vector<std::string> names;
      for (int c = 0; c < channels; ++c) names.push_back("channel" + std::to_string(c));
      return names;
    }
  }
}

void write_exr(const fs::path& path, const ImageF& image, std::vector<std::string> channel_names,
               bool half) {
  require(!image.empty(), path.string() + ": cannot write an empty image");
  if (channel_names.empty()) channel_names = default_channel_names(image.channels());
  require(static_cast<int>(channel_names.size()) == image.channels(),
          path.string() + ": channel names do not match the channel count");
  OIIO::ImageSpec spec(image.width(), image.height(), image.channels(),
                       half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.channelnames = channel_names;
  spec.attribute("compression", "zip");
  write_pixels(path, spec, OIIO::TypeDesc::FLOAT, image.data());
}

void write_png(const fs::path& path, const ImageF& linear, ColorEncoding encoding, int bits, int compression) {
  require(bits == 8 || bits == 16, path.string() + ": PNG bits must be 8 or 16");
  require(compression >= 1 && compression <= 9, path.string() + ": PNG compression must be 1 to 9");
  require(!linear.empty(), path.string() + ": cannot write an empty image");
  ImageF encoded = linear;
  for (float& v : encoded.values()) v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
  encode_from_linear(encoded, encoding);
  OIIO::ImageSpec spec(encoded.width(), encoded.height(), encoded.channels(),
                       bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
  spec.attribute("png:compressionLevel", compression);
  // OpenImageIO rounds float to integer types to nearest.
  write_pixels(path, spec, OIIO::TypeDesc::FLOAT, encoded.data());
}

void write_png_u16(const fs::path& path, const ImageU16& image) {
  require(!image.empty(), path.string() + ": cannot write an empty image");
  OIIO::ImageSpec spec(image.width(), image.height(), image.channels(), OIIO::TypeDesc::UINT16);
  write_pixels(path, spec, OIIO::TypeDesc::UINT16, image.data());
}

void write_depth_png(const fs::path& path, const ImageF& depth_metres, double depth_scale) {
  require(depth_scale > 0.0, "write_depth_png: depth_scale must be > 0");
  require(depth_metres.channels() == 1, "write_depth_png: depth must have one channel");
  ImageU16 raw(depth_metres.width(), depth_metres.height(), 1);
  constexpr double kMax = std::numeric_limits<std::uint16_t>::max();
  std::transform(depth_metres.values().begin(), depth_metres.values().end(), raw.values().begin(),
                 [depth_scale](float z) {
                   const double scaled = std::round(static_cast<double>(z) * depth_scale);
                   return static_cast<std::uint16_t>(std::isfinite(scaled) && scaled > 0.0 && scaled <= kMax ? scaled : 0.0);
                 });
  write_png_u16(path, raw);
}

bool is_image_file(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const std::vector<std::string> kKnown = {".png", ".jpg", ".jpeg", ".exr", ".tif", ".tiff"};
  return std::find(kKnown.begin(), kKnown.end(), extension) != kKnown.end();
}

}  // namespace intrinsic::io
