#include "intrinsic/io/image_io.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <functional>

#include "intrinsic/core/error.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

ImageF gradient(int w, int h, int channels) {
  ImageF image(w, h, channels);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) image(x, y, c) = (x + 3 * y + 7 * c) % 17 / 16.0f;
  return image;
}

TEST(ImageIo, ExrFloatRoundTripIsExact) {
  test::TempDir dir;
  const ImageF image = gradient(9, 5, 3);
  write_exr(dir / "a.exr", image, {}, /*half=*/false);
  EXPECT_EQ(test::max_abs_difference(read_image(dir / "a.exr"), image), 0.0);
  const ImageInfo info = read_image_info(dir / "a.exr");
  EXPECT_TRUE(info.is_float);
  EXPECT_EQ(info.bits_per_channel, 32);
}

TEST(ImageIo, ExrHalfRoundTripWithinHalfPrecision) {
  test::TempDir dir;
  ImageF image = gradient(4, 4, 1);
  image(1, 1) = 123.456f;
  write_exr(dir / "h.exr", image);
  const ImageF back = read_image(dir / "h.exr");
  EXPECT_EQ(read_image_info(dir / "h.exr").bits_per_channel, 16);
  for (std::size_t i = 0; i < image.size(); ++i)
    EXPECT_NEAR(back.data()[i], image.data()[i], std::abs(image.data()[i]) * 1e-3 + 1e-4);
}

TEST(ImageIo, Png8DecodesSrgbToLinear) {
  test::TempDir dir;
  const ImageF linear = gradient(6, 4, 3);
  write_png(dir / "a.png", linear);
  const ImageInfo info = read_image_info(dir / "a.png");
  EXPECT_EQ(info.bits_per_channel, 8);
  EXPECT_FALSE(info.is_float);
  const ImageF back = read_image(dir / "a.png");
  ASSERT_TRUE(back.same_shape(linear));
  // One 8-bit sRGB level near white is about 0.9% of linear value.
  for (std::size_t i = 0; i < linear.size(); ++i) EXPECT_NEAR(back.data()[i], linear.data()[i], 5e-3);
  // Raw values are the encoded levels, rounded to nearest.
  const ImageU16 raw = read_image_u16(dir / "a.png");
  EXPECT_EQ(raw(1, 0, 0), static_cast<int>(std::lround(linear_to_srgb(linear(1, 0, 0)) * 255.0f)));
}

TEST(ImageIo, Png16KeepsPrecision) {
  test::TempDir dir;
  const ImageF linear = gradient(6, 4, 3);
  write_png(dir / "a.png", linear, ColorEncoding::kLinear, 16);
  EXPECT_EQ(read_image_info(dir / "a.png").bits_per_channel, 16);
  EXPECT_LT(test::max_abs_difference(read_image(dir / "a.png", ColorEncoding::kLinear), linear), 1e-5);
}

TEST(ImageIo, RgbaPngKeepsStoredColourUnderAlpha) {
  test::TempDir dir;
  ImageU16 rgba(3, 1, 4, 0);
  const std::uint16_t values[] = {65535, 65535, 65535, 0, 0, 65535, 0, 65535, 51400, 0, 0, 38550};
  std::copy(std::begin(values), std::end(values), rgba.data());
  write_png_u16(dir / "a.png", rgba);
  // Neither premultiplied on reading nor divided by alpha on writing.
  const ImageU16 back = read_image_u16(dir / "a.png");
  for (int i = 0; i < 12; ++i) EXPECT_EQ(back.data()[i], values[i]) << i;
  const ImageF linear = read_image(dir / "a.png", ColorEncoding::kLinear);
  EXPECT_EQ(linear(0, 0, 0), 1.0f);
  EXPECT_EQ(linear(0, 0, 3), 0.0f);
}

TEST(ImageIo, DepthPngRoundTripsAtTheScale) {
  test::TempDir dir;
  ImageF depth(3, 2, 1, 0.0f);
  depth(0, 0) = 1.2346f;
  depth(1, 0) = 0.0f;
  depth(2, 1) = 100.0f;  // beyond 65535 / 5000 m: written as invalid
  write_depth_png(dir / "d.png", depth, 5000.0);
  const ImageU16 raw = read_image_u16(dir / "d.png");
  EXPECT_EQ(raw(0, 0), 6173);
  EXPECT_EQ(raw(2, 1), 0);
  const ImageF back = read_depth(dir / "d.png", 5000.0);
  EXPECT_FLOAT_EQ(back(0, 0), 6173.0f / 5000.0f);
  EXPECT_EQ(back(1, 0), 0.0f);
}

TEST(ImageIo, JpegAndTiffRead) {
  test::TempDir dir;
  const ImageF linear = gradient(16, 16, 3);
  write_png(dir / "a.tif", linear);
  EXPECT_LT(test::max_abs_difference(read_image(dir / "a.tif"), linear), 5e-3);
  write_png(dir / "a.jpg", linear);
  const ImageF jpeg = read_image(dir / "a.jpg");
  EXPECT_EQ(jpeg.width(), 16);
  EXPECT_EQ(jpeg.channels(), 3);
}

TEST(ImageIo, MissingFileNamesThePath) {
  try {
    read_image("/nonexistent/dir/img.png");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/img.png"), std::string::npos);
  }
}

TEST(ImageIo, TruncatedAndCorruptFilesThrow) {
  test::TempDir dir;
  write_png(dir / "full.png", gradient(64, 64, 3));
  write_png(dir / "full.jpg", gradient(64, 64, 3));
  for (const std::string name : {"full.png", "full.jpg"}) {
    std::ifstream in(dir / name, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const std::string cut = "cut" + std::filesystem::path(name).extension().string();
    test::write_text(dir / cut, bytes.substr(0, bytes.size() / 2));
    EXPECT_THROW(read_image(dir / cut), IoError) << name;
  }
  test::write_text(dir / "garbage.png", "this is not a png file at all");
  EXPECT_THROW(read_image(dir / "garbage.png"), IoError);
  test::write_text(dir / "text.xyz", "hello");
  EXPECT_THROW(read_image(dir / "text.xyz"), IoError);
}

// Found by fuzz/: 69 bytes of PNG declaring 30000 x 30000 RGBA16 pixels made read_image allocate
// 7 GB and spend half a minute before it found the pixel data missing.
TEST(ImageIo, AHeaderDeclaringFarMorePixelsThanTheFileHoldsIsRefused) {
  test::TempDir dir;
  const unsigned char png[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00,
      0x75, 0x30, 0x00, 0x00, 0x75, 0x30, 0x10, 0x06, 0x00, 0x00, 0x00, 0x36, 0xb7, 0x24, 0xf9, 0x00, 0x00, 0x00,
      0x0c, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0xa0, 0x3d, 0x00, 0x00, 0x00, 0x64, 0x00, 0x01, 0x86,
      0x64, 0x3c, 0x35, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  test::write_text(dir / "huge.png", std::string(reinterpret_cast<const char*>(png), sizeof png));
  ASSERT_EQ(read_image_info(dir / "huge.png").width, 30000);
  try {
    read_image(dir / "huge.png");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("far more than the file can hold"), std::string::npos) << e.what();
  }
}

// Found by fuzz/: an EXR header attribute declaring 271 MB, in a file of 600 bytes, made
// OpenEXR allocate that much before it found the bytes missing; a size field can declare 2 GB.
TEST(ImageIo, AnExrHeaderAttributeLargerThanTheFileIsRefused) {
  test::TempDir dir;
  write_exr(dir / "good.exr", ImageF(4, 3, 3, 0.5f));
  std::string bytes = test::read_text(dir / "good.exr");
  // The first attribute: name and type, each NUL-terminated, after the 8 bytes of magic number
  // and version, then its int32 size.
  const std::size_t type_at = bytes.find('\0', 8) + 1;
  const std::size_t size_at = bytes.find('\0', type_at) + 1;
  const std::string name = bytes.substr(8, type_at - 9);
  const std::int32_t huge = 0x7fffffff;
  bytes.replace(size_at, 4, reinterpret_cast<const char*>(&huge), 4);
  test::write_text(dir / "huge.exr", bytes);
  for (const auto& read : {std::function<void()>([&] { read_image(dir / "huge.exr"); }),
                           std::function<void()>([&] { read_image_info(dir / "huge.exr"); })}) {
    try {
      read();
      FAIL() << "expected IoError";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("huge.exr: corrupt or truncated EXR header: attribute '" + name + "'"),
                std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("declares 2147483647 bytes"), std::string::npos) << e.what();
    }
  }
  // Cut within the header: the attribute walk runs out of bytes.
  test::write_text(dir / "cut.exr", bytes.substr(0, size_at + 2));
  EXPECT_THROW(read_image(dir / "cut.exr"), IoError);
  EXPECT_EQ(read_image(dir / "good.exr").width(), 4);
}

TEST(ImageIo, FailedWriteLeavesNoFile) {
  test::TempDir dir;
  EXPECT_THROW(write_exr(dir / "bad.exr", gradient(2, 2, 3), {"R", "G"}), InvalidArgument);
  EXPECT_THROW(write_png(dir / "x.unknownformat", gradient(2, 2, 3)), IoError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(ImageIo, FloatFileIsNotRawInteger) {
  test::TempDir dir;
  write_exr(dir / "f.exr", gradient(2, 2, 1));
  EXPECT_THROW(read_image_u16(dir / "f.exr"), IoError);
}

}  // namespace
}  // namespace intrinsic::io
