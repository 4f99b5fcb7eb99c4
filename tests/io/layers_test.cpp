#include "intrinsic/io/layers.hpp"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/version.hpp"
#include "intrinsic/io/image_io.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

// Half has an 11-bit significand: relative rounding error at most 2^-11; values below 2^-14
// are subnormal with an absolute step of 2^-24.
void expect_within_half(float actual, float expected) {
  EXPECT_NEAR(actual, expected, std::abs(expected) * 0x1p-11f + 0x1p-24f);
}

ImageF pattern(int w, int h, int channels, float scale, float offset) {
  ImageF image(w, h, channels);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c)
        image(x, y, c) = offset + scale * static_cast<float>((x * 7 + y * 13 + c * 5) % 23) / 23.0f;
  return image;
}

IntrinsicLayers sample_layers(int w, int h) {
  IntrinsicLayers layers;
  layers.albedo = pattern(w, h, 3, 0.9f, 0.05f);
  layers.shading = pattern(w, h, 1, 3.0f, 0.001f);
  layers.input = ImageF(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        layers.input(x, y, c) = layers.albedo(x, y, c) * layers.shading(x, y);
  return layers;
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path());
  return files;
}

TEST(Layers, RoundTripWithinHalfPrecisionBroadcastsGreyShading) {
  test::TempDir dir;
  IntrinsicLayers layers = sample_layers(7, 5);
  layers.input(3, 2, 1) = 1000.5f;  // HDR values survive
  layers.stroke_id = ImageU8(7, 5, 1);
  for (int i = 0; i < 35; ++i) layers.stroke_id.data()[i] = static_cast<std::uint8_t>(i * 7 + 10);
  layers.stroke_id(6, 4) = 255;
  layers.mask = ImageF(7, 5, 1, 1.0f);
  layers.mask(0, 0) = 0.0f;
  layers.mask(1, 0) = 0.5f;
  layers.metadata = {{"solver", "irls"}, {"lambda_shading", "0.5"}, {"version", "not this one"}};
  write_layers(dir / "f.exr", layers);

  const IntrinsicLayers back = read_layers(dir / "f.exr");
  ASSERT_TRUE(back.input.same_shape(layers.input));
  ASSERT_TRUE(back.albedo.same_shape(layers.albedo));
  ASSERT_EQ(back.shading.channels(), 3);
  ASSERT_TRUE(back.shading.same_size(layers.shading));
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) {
      for (int c = 0; c < 3; ++c) {
        expect_within_half(back.input(x, y, c), layers.input(x, y, c));
        expect_within_half(back.albedo(x, y, c), layers.albedo(x, y, c));
        expect_within_half(back.shading(x, y, c), layers.shading(x, y));
      }
      EXPECT_EQ(back.stroke_id(x, y), layers.stroke_id(x, y));
      EXPECT_EQ(back.mask(x, y), layers.mask(x, y));  // 0, 0.5 and 1 are exact in half
    }
  EXPECT_EQ(back.metadata.at("solver"), "irls");
  EXPECT_EQ(back.metadata.at("lambda_shading"), "0.5");
  EXPECT_EQ(back.metadata.at("version"), kVersionString);
  EXPECT_EQ(back.metadata.size(), 3u);
}

TEST(Layers, FileIsHalfZipWithTheDesignedChannelsAndAttributes) {
  test::TempDir dir;
  IntrinsicLayers layers = sample_layers(4, 3);
  layers.mask = ImageF(4, 3, 1, 1.0f);
  layers.metadata = {{"options", "{\"lambda\": 1}"}};
  write_layers(dir / "f.exr", layers);

  // Checked through OpenImageIO directly, not through read_layers.
  auto input = OIIO::ImageInput::open((dir / "f.exr").string());
  ASSERT_TRUE(input);
  const OIIO::ImageSpec& spec = input->spec();
  EXPECT_EQ(input->format_name(), std::string("openexr"));
  EXPECT_EQ(spec.format, OIIO::TypeDesc::HALF);
  EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
  EXPECT_EQ(spec.get_string_attribute("intrinsic:version"), kVersionString);
  EXPECT_EQ(spec.get_string_attribute("intrinsic:options"), "{\"lambda\": 1}");
  std::vector<std::string> names(spec.channelnames.begin(), spec.channelnames.end());
  std::sort(names.begin(), names.end());
  const std::vector<std::string> expected = {"B",         "G",        "R",      "albedo.B",
                                             "albedo.G",  "albedo.R", "mask.Y", "shading.B",
                                             "shading.G", "shading.R"};
  EXPECT_EQ(names, expected);
}

TEST(Layers, RgbShadingKeepsItsChannels) {
  test::TempDir dir;
  IntrinsicLayers layers = sample_layers(3, 2);
  layers.shading = pattern(3, 2, 3, 2.0f, 0.1f);
  write_layers(dir / "f.exr", layers);
  const IntrinsicLayers back = read_layers(dir / "f.exr");
  for (std::size_t i = 0; i < layers.shading.size(); ++i)
    expect_within_half(back.shading.data()[i], layers.shading.data()[i]);
}

TEST(Layers, OptionalChannelsAbsentReadBackEmpty) {
  test::TempDir dir;
  write_layers(dir / "f.exr", sample_layers(3, 2));
  EXPECT_EQ(read_image_info(dir / "f.exr").channels, 9);
  const IntrinsicLayers back = read_layers(dir / "f.exr");
  EXPECT_TRUE(back.stroke_id.empty());
  EXPECT_TRUE(back.mask.empty());
  EXPECT_EQ(back.metadata.size(), 1u);  // version only
}

TEST(Layers, ReaderFindsChannelsByNameInAnyOrder) {
  test::TempDir dir;
  const std::vector<std::string> names = {"shading.B", "mask.Y",   "albedo.G",  "R",
                                          "stroke.id", "B",        "shading.R", "albedo.B",
                                          "G",         "albedo.R", "shading.G"};
  // Channel k of every pixel holds 10 k + (x + y) / 8 (stroke.id: 10 k + x + y), so each value
  // tells which channel it came from.
  ImageF image(4, 2, static_cast<int>(names.size()));
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int k = 0; k < image.channels(); ++k)
        image(x, y, k) =
            10.0f * k + static_cast<float>(x + y) / (names[k] == "stroke.id" ? 1.0f : 8.0f);
  write_exr(dir / "shuffled.exr", image, names, /*half=*/false);

  const IntrinsicLayers layers = read_layers(dir / "shuffled.exr");
  auto expected = [&](const std::string& name, int x, int y) {
    const auto k = std::find(names.begin(), names.end(), name) - names.begin();
    return image(x, y, static_cast<int>(k));
  };
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) {
      EXPECT_EQ(layers.input(x, y, 0), expected("R", x, y));
      EXPECT_EQ(layers.input(x, y, 2), expected("B", x, y));
      EXPECT_EQ(layers.albedo(x, y, 0), expected("albedo.R", x, y));
      EXPECT_EQ(layers.albedo(x, y, 1), expected("albedo.G", x, y));
      EXPECT_EQ(layers.shading(x, y, 1), expected("shading.G", x, y));
      EXPECT_EQ(layers.shading(x, y, 2), expected("shading.B", x, y));
      EXPECT_EQ(layers.mask(x, y), expected("mask.Y", x, y));
      EXPECT_EQ(layers.stroke_id(x, y), expected("stroke.id", x, y));
    }
}

TEST(Layers, FileMissingAChannelIsRejected) {
  test::TempDir dir;
  ImageF image(2, 2, 8, 0.5f);
  write_exr(dir / "partial.exr", image,
            {"R", "G", "B", "albedo.R", "albedo.G", "albedo.B", "shading.R", "shading.G"});
  try {
    read_layers(dir / "partial.exr");
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_NE(std::string(error.what()).find("partial.exr"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("shading.B"), std::string::npos) << error.what();
  }
  EXPECT_THROW(read_layers(dir / "missing.exr"), IoError);
}

// Found by fuzz/: a header declaring 10000 x 10000 pixels with a table of chunks but no pixel
// data (5 kB) made read_layers allocate 4 GB before it found the data missing.
TEST(Layers, AHeaderDeclaringFarMorePixelsThanTheFileHoldsIsRefused) {
  test::TempDir dir;
  write_layers(dir / "small.exr", sample_layers(1, 1));
  std::ifstream in(dir / "small.exr", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  // After the 8-byte magic and version, attributes (name, type, int32 size, value) up to an
  // empty name; the table of chunk offsets follows.
  std::size_t end = 8;
  while (bytes.at(end) != '\0') {
    const std::size_t type_end = bytes.find('\0', bytes.find('\0', end) + 1);
    std::int32_t size = 0;
    std::memcpy(&size, bytes.data() + type_end + 1, sizeof size);
    end = type_end + 1 + sizeof size + static_cast<std::size_t>(size);
  }
  const std::string window_attribute("dataWindow\0box2i\0", 17);
  const std::size_t window = bytes.find(window_attribute) + window_attribute.size() + sizeof(std::int32_t);
  std::string huge = bytes.substr(0, end + 1);
  const std::int32_t box[4] = {0, 0, 9999, 9999};
  std::memcpy(huge.data() + window, box, sizeof box);
  huge += std::string(10000 / 16 * sizeof(std::uint64_t), '\0');  // ZIP: 16 lines a chunk
  test::write_text(dir / "huge.exr", huge);
  ASSERT_EQ(read_image_info(dir / "huge.exr").width, 10000);
  try {
    read_layers(dir / "huge.exr");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("far more than the file can hold"), std::string::npos) << e.what();
  }
}

TEST(Layers, ReaderRejectsNonFiniteValuesAndBadStrokeIds) {
  test::TempDir dir;
  const std::vector<std::string> names = {"R",         "G",        "B",         "albedo.R",
                                          "albedo.G",  "albedo.B", "shading.R", "shading.G",
                                          "shading.B", "stroke.id"};
  ImageF image(2, 2, 10, 0.5f);
  image(1, 0, 9) = 3.0f;
  image(1, 1, 4) = std::numeric_limits<float>::quiet_NaN();
  write_exr(dir / "nan.exr", image, names, /*half=*/false);
  EXPECT_THROW(read_layers(dir / "nan.exr"), ParseError);
  image(1, 1, 4) = 0.5f;
  image(1, 0, 9) = 2.5f;  // not an integer id
  write_exr(dir / "id.exr", image, names, /*half=*/false);
  EXPECT_THROW(read_layers(dir / "id.exr"), ParseError);
}

TEST(Layers, NonFiniteOrUnrepresentableValuesAreRejectedNamingTheLayer) {
  struct Case {
    const char* layer;
    void (*spoil)(IntrinsicLayers&);
  };
  const Case cases[] = {
      {"albedo",
       [](IntrinsicLayers& l) { l.albedo(1, 1, 2) = std::numeric_limits<float>::quiet_NaN(); }},
      {"shading",
       [](IntrinsicLayers& l) { l.shading(0, 1) = std::numeric_limits<float>::infinity(); }},
      {"input",
       [](IntrinsicLayers& l) { l.input(2, 0, 0) = 70000.0f; }},  // beyond half: would be Inf
      {"mask",
       [](IntrinsicLayers& l) {
         l.mask = ImageF(3, 2, 1, -std::numeric_limits<float>::infinity());
       }},
  };
  for (const Case& c : cases) {
    test::TempDir dir;
    IntrinsicLayers layers = sample_layers(3, 2);
    c.spoil(layers);
    try {
      write_layers(dir / "f.exr", layers);
      ADD_FAILURE() << c.layer << ": expected InvalidArgument";
    } catch (const InvalidArgument& error) {
      EXPECT_NE(std::string(error.what()).find(std::string("IntrinsicLayers.") + c.layer),
                std::string::npos)
          << error.what();
      EXPECT_NE(std::string(error.what()).find("f.exr"), std::string::npos) << error.what();
    }
    EXPECT_TRUE(files_in(dir.path()).empty()) << c.layer;
  }
}

TEST(Layers, WrongShapesAreRejectedNamingTheLayer) {
  IntrinsicLayers layers = sample_layers(3, 2);
  layers.validate();
  layers.albedo = ImageF(3, 3, 3);
  EXPECT_THROW(
      {
        try {
          layers.validate();
        } catch (const InvalidArgument& error) {
          EXPECT_NE(std::string(error.what()).find("albedo"), std::string::npos);
          throw;
        }
      },
      InvalidArgument);
  layers = sample_layers(3, 2);
  layers.shading = ImageF(3, 2, 2);
  EXPECT_THROW(layers.validate(), InvalidArgument);
  layers = sample_layers(3, 2);
  layers.stroke_id = ImageU8(2, 2, 1);
  EXPECT_THROW(layers.validate(), InvalidArgument);
  layers = sample_layers(3, 2);
  layers.metadata[""] = "x";
  EXPECT_THROW(layers.validate(), InvalidArgument);
}

TEST(Layers, FailedWriteLeavesNoFileBehind) {
  test::TempDir dir;
  // A failed write over an existing file leaves it as it was.
  IntrinsicLayers good = sample_layers(3, 2);
  good.metadata["run"] = "first";
  write_layers(dir / "f.exr", good);
  IntrinsicLayers bad = sample_layers(3, 2);
  bad.albedo(0, 0, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(write_layers(dir / "f.exr", bad), InvalidArgument);
  EXPECT_EQ(read_layers(dir / "f.exr").metadata.at("run"), "first");
  // A write that fails in the file system (the target is a non-empty folder) leaves no
  // temporary file.
  fs::create_directories(dir / "taken.exr" / "inside");
  EXPECT_THROW(write_layers(dir / "taken.exr", good), IoError);
  std::vector<fs::path> files = files_in(dir.path());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<fs::path>{dir / "f.exr", dir / "taken.exr"}));
}

TEST(Layers, ShadingPreviewIsScaledByThe99thPercentile) {
  test::TempDir dir;
  IntrinsicLayers layers;
  layers.input = ImageF(10, 10, 3, 0.25f);
  layers.albedo = ImageF(10, 10, 3, 0.25f);
  layers.shading = ImageF(10, 10, 1);
  // Values 0.04, 0.08, ..., 4.00: rank floor(0.99 * 99) = 98 of the sorted values is 3.96.
  for (int i = 0; i < 100; ++i) layers.shading.data()[i] = 0.04f * static_cast<float>(i + 1);
  const auto paths = write_previews(dir / "frame7", layers);
  ASSERT_EQ(paths.size(), 3u);
  EXPECT_EQ(paths[0], dir / "frame7.input.png");
  EXPECT_EQ(paths[1], dir / "frame7.albedo.png");
  EXPECT_EQ(paths[2], dir / "frame7.shading.png");
  // Linear 0.25 is sRGB 0.5371, 8-bit level 137.
  EXPECT_EQ(read_image_u16(paths[0])(4, 4, 1), 137);
  EXPECT_EQ(read_image_u16(paths[1])(4, 4, 2), 137);
  // Pixel (x, y) holds 0.04 (10 y + x + 1).
  const ImageU16 shading = read_image_u16(paths[2]);
  EXPECT_EQ(shading(2, 3), 156);  // 1.32 / 3.96 = 1/3: sRGB 0.6124, level 156
  EXPECT_EQ(shading(8, 9), 255);  // 3.96 reaches white
  EXPECT_EQ(shading(9, 9), 255);  // 4.00 saturates
  EXPECT_EQ(shading(8, 4), 187);  // 1.96 / 3.96 = 0.4949: sRGB 0.7320, level 187

  // With a mask, only the solved pixels count: values up to 2.00, rank 48 of 50 is 1.96.
  layers.mask = ImageF(10, 10, 1, 1.0f);
  for (int i = 50; i < 100; ++i) layers.mask.data()[i] = 0.0f;
  write_previews(dir / "masked", layers);
  const ImageU16 masked = read_image_u16(dir / "masked.shading.png");
  EXPECT_EQ(masked(6, 0), 106);  // 0.28 / 1.96 = 1/7: sRGB 0.4140, level 106
  EXPECT_EQ(masked(8, 4), 255);  // 1.96 reaches white
}

}  // namespace
}  // namespace intrinsic::io
