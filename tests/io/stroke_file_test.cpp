#include "intrinsic/io/stroke_file.hpp"

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/io/image_io.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

TEST(StrokeFile, TypeNamesRoundTrip) {
  for (StrokeType type :
       {StrokeType::kConstantShading, StrokeType::kConstantReflectance, StrokeType::kRecolor})
    EXPECT_EQ(parse_stroke_type(to_string(type)), type);
  EXPECT_EQ(to_string(StrokeType::kRecolor), "recolor");
  EXPECT_FALSE(parse_stroke_type("Recolor").has_value());
}

TEST(StrokeFile, ReadsTheDocumentedExample) {
  test::TempDir dir;
  // The example of docs/strokes.md.
  test::write_text(dir / "s.json", R"({"version": 1, "strokes": [
  {"type": "constant_shading", "radius_px": 4, "points": [[120, 80], [180.5, 84], [230, 120]]},
  {"type": "constant_reflectance", "fill": true, "points": [[40, 300]]},
  {"type": "recolor", "color": [0.6, 0.05, 0.02], "radius_px": 8, "frame": 12,
   "points": [[310, 200], [330, 210]]},
  {"type": "constant_reflectance", "pixels": [[10, 10], [11, 10], [11, 11]]}
]})");
  const std::vector<Stroke> strokes = read_strokes(dir / "s.json");
  ASSERT_EQ(strokes.size(), 4u);
  EXPECT_EQ(strokes[0].type, StrokeType::kConstantShading);
  EXPECT_EQ(strokes[0].radius_px, 4.0f);
  EXPECT_FALSE(strokes[0].fill);
  EXPECT_FALSE(strokes[0].frame.has_value());
  EXPECT_EQ(strokes[0].points, (std::vector<Eigen::Vector2f>{{120, 80}, {180.5f, 84}, {230, 120}}));
  EXPECT_TRUE(strokes[0].pixels.empty());
  EXPECT_EQ(strokes[1].type, StrokeType::kConstantReflectance);
  EXPECT_TRUE(strokes[1].fill);
  EXPECT_EQ(strokes[1].radius_px, 5.0f);  // the default
  EXPECT_EQ(strokes[2].type, StrokeType::kRecolor);
  EXPECT_EQ(strokes[2].color, Eigen::Vector3f(0.6f, 0.05f, 0.02f));
  EXPECT_EQ(strokes[2].frame, 12);
  EXPECT_EQ(strokes[3].pixels, (std::vector<Eigen::Vector2i>{{10, 10}, {11, 10}, {11, 11}}));
  EXPECT_TRUE(strokes[3].points.empty());
}

TEST(StrokeFile, WriteThenReadGivesTheSameStrokes) {
  test::TempDir dir;
  std::vector<Stroke> strokes(3);
  strokes[0].points = {{0.1f, 2.75f}, {1e-3f, 1234.5f}};
  strokes[0].radius_px = 2.5f;
  strokes[1].type = StrokeType::kRecolor;
  strokes[1].color = {0.1f, 0.2f, 1.0f};
  strokes[1].frame = 0;
  strokes[1].fill = true;
  strokes[1].points = {{3, 4}};
  strokes[2].type = StrokeType::kConstantReflectance;
  strokes[2].pixels = {{0, 0}, {5, 7}};
  write_strokes(dir / "s.json", strokes);
  const std::vector<Stroke> back = read_strokes(dir / "s.json");
  ASSERT_EQ(back.size(), strokes.size());
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    EXPECT_EQ(back[i].type, strokes[i].type);
    EXPECT_EQ(back[i].color, strokes[i].color);
    EXPECT_EQ(back[i].radius_px, strokes[i].radius_px);
    EXPECT_EQ(back[i].fill, strokes[i].fill);
    EXPECT_EQ(back[i].frame, strokes[i].frame);
    EXPECT_EQ(back[i].points, strokes[i].points);
    EXPECT_EQ(back[i].pixels, strokes[i].pixels);
  }
  EXPECT_TRUE(read_strokes([&] {
                write_strokes(dir / "empty.json", {});
                return dir / "empty.json";
              }())
                  .empty());
}

TEST(StrokeFile, InvalidStrokesAreNotWritten) {
  test::TempDir dir;
  std::vector<Stroke> strokes(2);
  strokes[0].points = {{1, 1}};
  strokes[1].points = {{1, 1}};
  strokes[1].radius_px = -1.0f;
  try {
    write_strokes(dir / "s.json", strokes);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("strokes[1].radius_px"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(dir / "s.json"));
}

TEST(StrokeFile, MalformedFilesNameTheStrokeAndField) {
  test::TempDir dir;
  const std::string good = R"({"type": "constant_shading", "points": [[1, 2]]})";
  const std::pair<std::string, std::string> cases[] = {
      {R"({"strokes": [)" + good + ",", ":1: invalid JSON"},
      {"{\n\"strokes\": [\n" + good + "\n  oops]}", ":4: invalid JSON"},
      {R"([])", "top level: must be an object"},
      {R"({"stroke": []})", "top level: unknown field 'stroke'"},
      {R"({"version": 1})", "strokes: missing or not an array"},
      {R"({"version": 2, "strokes": []})", "version: unsupported version 2"},
      {R"({"strokes": [)" + good + R"(, 7]})", "strokes[1]: must be an object"},
      {R"({"strokes": [{"points": [[1, 2]]}]})", "strokes[0].type: missing"},
      {R"({"strokes": [{"type": "shadow", "points": [[1, 2]]}]})",
       "strokes[0].type: unknown type \"shadow\""},
      {R"({"strokes": [{"type": 3, "points": [[1, 2]]}]})", "strokes[0].type: must be a string"},
      {R"({"strokes": [)" + good + R"(, {"type": "constant_shading"}]})",
       "strokes[1].points: a stroke needs at least one point"},
      {R"({"strokes": [{"type": "constant_shading", "points": []}]})",
       "strokes[0].points: a stroke needs at least one point"},
      {R"({"strokes": [{"type": "constant_shading", "points": [[1, 2], [3]]}]})",
       "strokes[0].points[1]: must be a pair"},
      {R"({"strokes": [{"type": "constant_shading", "points": [[1, "2"]]}]})",
       "strokes[0].points[0]: must be a number"},
      {R"({"strokes": [{"type": "constant_shading", "points": [[1, 1e300]]}]})",
       "strokes[0].points[0]: must be a finite number"},
      {R"({"strokes": [{"type": "constant_shading", "points": [[1, 1e400]]}]})",
       "invalid JSON: [json.exception.out_of_range.406] number overflow"},  // found by fuzz/
      {R"({"strokes": [{"type": "constant_shading", "pixels": [[1, 2.5]]}]})",
       "strokes[0].pixels[0]: must be an integer"},
      {R"({"strokes": [{"type": "constant_shading", "pixels": [[-1, 2]]}]})",
       "strokes[0].pixels: pixel 0 has a negative coordinate"},
      {R"({"strokes": [{"type": "constant_shading", "radius_px": -2, "points": [[1, 2]]}]})",
       "strokes[0].radius_px: must be a finite number > 0"},
      {R"({"strokes": [{"type": "constant_shading", "radius_px": 0, "points": [[1, 2]]}]})",
       "strokes[0].radius_px: must be a finite number > 0"},
      {R"({"strokes": [{"type": "constant_shading", "fill": 1, "points": [[1, 2]]}]})",
       "strokes[0].fill: must be true or false"},
      {R"({"strokes": [{"type": "constant_shading", "frame": -1, "points": [[1, 2]]}]})",
       "strokes[0].frame: must be >= 0"},
      {R"({"strokes": [{"type": "constant_shading", "frame": 1.5, "points": [[1, 2]]}]})",
       "strokes[0].frame: must be an integer"},
      {R"({"strokes": [{"type": "recolor", "points": [[1, 2]]}]})", "strokes[0].color: missing"},
      {R"({"strokes": [{"type": "recolor", "color": [0.5, 1.2, 0], "points": [[1, 2]]}]})",
       "strokes[0].color: components must lie in [0, 1]"},
      {R"({"strokes": [{"type": "recolor", "color": [-0.1, 0, 0], "points": [[1, 2]]}]})",
       "strokes[0].color: components must lie in [0, 1]"},
      {R"({"strokes": [{"type": "recolor", "color": [0.5, 0.5], "points": [[1, 2]]}]})",
       "strokes[0].color: must be [r, g, b]"},
      {R"({"strokes": [{"type": "constant_shading", "color": [0.5, 0.5, 0.5], "points": [[1, 2]]}]})",
       "strokes[0].color: only recolor strokes"},
      {R"({"strokes": [{"type": "constant_shading", "radius": 3, "points": [[1, 2]]}]})",
       "strokes[0]: unknown field 'radius'"},
  };
  int i = 0;
  for (const auto& [text, needle] : cases) {
    const fs::path path = dir / ("s" + std::to_string(i++) + ".json");
    test::write_text(path, text);
    try {
      read_strokes(path);
      ADD_FAILURE() << text << ": expected ParseError containing '" << needle << "'";
    } catch (const ParseError& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find(path.string()), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << "expected '" << needle << "' in: " << what;
    }
  }
  EXPECT_THROW(read_strokes(dir / "absent.json"), IoError);
}

// Found by fuzz/: the error message printed the value with dump(), one stack frame per level.
TEST(StrokeFile, ADeeplyNestedValueIsAnErrorNotAStackOverflow) {
  test::TempDir dir;
  const std::size_t depth = 100000;
  test::write_text(dir / "deep.json", R"({"strokes": [{"type": "constant_shading", "points": [)" +
                                          std::string(depth, '[') + std::string(depth, ']') + "]}]}");
  try {
    read_strokes(dir / "deep.json");
    ADD_FAILURE() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_NE(std::string(error.what()).find("strokes[0].points[0]: must be a pair [x, y], is a deeply nested array"),
              std::string::npos)
        << error.what();
  }
}

// An RGB image, black unless painted.
ImageU16 canvas(int w, int h, int channels = 3) { return ImageU16(w, h, channels, 0); }

void paint(ImageU16& image, int x, int y, std::initializer_list<std::uint16_t> value) {
  int c = 0;
  for (std::uint16_t v : value) image(x, y, c++) = v;
}

// Writes 8-bit levels as an 8-bit PNG (write_png with linear encoding rounds v · 255).
void write_png8(const fs::path& path, const ImageU16& levels) {
  ImageF values(levels.width(), levels.height(), levels.channels());
  for (std::size_t i = 0; i < levels.size(); ++i) values.data()[i] = levels.data()[i] / 255.0f;
  write_png(path, values, ColorEncoding::kLinear, 8);
  ASSERT_EQ(read_image_info(path).bits_per_channel, 8);
  ASSERT_EQ(read_image_u16(path).values()[0], levels.values()[0]);
}

TEST(Scribbles, RegionsOfEachColourBecomeStrokes) {
  test::TempDir dir;
  ImageU16 image = canvas(8, 6);
  // Two red blobs that do not touch, one of them joined only diagonally within itself.
  for (auto [x, y] : {std::pair{1, 1}, {2, 1}, {3, 2}}) paint(image, x, y, {255, 0, 0});
  for (auto [x, y] : {std::pair{6, 4}, {6, 5}}) paint(image, x, y, {200, 100, 127});
  // A green blob touching the first red one: a separate stroke of the other kind.
  for (auto [x, y] : {std::pair{1, 2}, {0, 3}}) paint(image, x, y, {0, 255, 0});
  paint(image, 5, 0, {127, 127, 127});  // dark: nothing
  write_png8(dir / "s.png", image);

  const std::vector<Stroke> strokes = read_scribbles(dir / "s.png");
  ASSERT_EQ(strokes.size(), 3u);
  EXPECT_EQ(strokes[0].type, StrokeType::kConstantShading);
  EXPECT_EQ(strokes[0].pixels, (std::vector<Eigen::Vector2i>{{1, 1}, {2, 1}, {3, 2}}));
  EXPECT_EQ(strokes[1].type, StrokeType::kConstantReflectance);
  EXPECT_EQ(strokes[1].pixels, (std::vector<Eigen::Vector2i>{{1, 2}, {0, 3}}));
  EXPECT_EQ(strokes[2].type, StrokeType::kConstantShading);
  EXPECT_EQ(strokes[2].pixels, (std::vector<Eigen::Vector2i>{{6, 4}, {6, 5}}));
  for (const Stroke& stroke : strokes) {
    EXPECT_TRUE(stroke.points.empty());
    EXPECT_FALSE(stroke.fill);
    EXPECT_FALSE(stroke.frame.has_value());
  }
}

TEST(Scribbles, TransparentPixelsAreNoStroke) {
  test::TempDir dir;
  ImageU16 image = canvas(4, 1, 4);
  paint(image, 0, 0, {255, 255, 255, 0});  // white but transparent
  paint(image, 1, 0, {0, 255, 0, 255});    // green
  paint(image, 2, 0, {255, 0, 0, 127});    // red, transparent
  paint(image, 3, 0, {200, 0, 0, 150});    // red, opaque enough: its stored colour counts
  write_png8(dir / "a.png", image);
  const std::vector<Stroke> strokes = read_scribbles(dir / "a.png");
  ASSERT_EQ(strokes.size(), 2u);
  EXPECT_EQ(strokes[0].type, StrokeType::kConstantReflectance);
  EXPECT_EQ(strokes[0].pixels, (std::vector<Eigen::Vector2i>{{1, 0}}));
  EXPECT_EQ(strokes[1].type, StrokeType::kConstantShading);
  EXPECT_EQ(strokes[1].pixels, (std::vector<Eigen::Vector2i>{{3, 0}}));
}

TEST(Scribbles, SixteenBitThresholdsAreScaled) {
  test::TempDir dir;
  ImageU16 image = canvas(3, 1);
  paint(image, 0, 0, {128 * 257, 128 * 257 - 1, 0});  // red
  paint(image, 2, 0, {0, 65535, 0});                  // green
  write_png_u16(dir / "s.png", image);
  ASSERT_EQ(read_image_info(dir / "s.png").bits_per_channel, 16);
  const std::vector<Stroke> strokes = read_scribbles(dir / "s.png");
  ASSERT_EQ(strokes.size(), 2u);
  EXPECT_EQ(strokes[0].type, StrokeType::kConstantShading);
  EXPECT_EQ(strokes[1].type, StrokeType::kConstantReflectance);
}

TEST(Scribbles, AnOffColourIsAnErrorNamingThePixel) {
  test::TempDir dir;
  ImageU16 image = canvas(6, 5);
  paint(image, 1, 1, {255, 0, 0});
  paint(image, 4, 3, {255, 255, 0});  // yellow
  paint(image, 5, 4, {255, 255, 255});
  write_png8(dir / "s8.png", image);
  try {
    read_scribbles(dir / "s8.png");
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("s8.png"), std::string::npos) << what;
    EXPECT_NE(what.find("pixel (4, 3) has colour (255, 255, 0)"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace intrinsic::io
