#include "intrinsic/strokes/rasterize.hpp"

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic::strokes {
namespace {

io::Stroke line(io::StrokeType type, std::vector<Eigen::Vector2f> points, float radius) {
  io::Stroke stroke;
  stroke.type = type;
  stroke.points = std::move(points);
  stroke.radius_px = radius;
  return stroke;
}

TEST(Rasterize, PolylineWeightFallsOffQuadratically) {
  const StrokeMap map = rasterize({line(io::StrokeType::kConstantShading, {{5, 10}, {25, 10}}, 4.0f)}, 32, 20);
  ASSERT_EQ(map.constraints.size(), 1u);
  EXPECT_EQ(map.id(15, 10), 1);
  EXPECT_FLOAT_EQ(map.weight(15, 10), 1.0f);
  // Distance 2 of radius 4: 1 - (2/4)^2.
  EXPECT_FLOAT_EQ(map.weight(15, 12), 0.75f);
  // Beyond the end cap: distance to (25, 10) is 3.
  EXPECT_FLOAT_EQ(map.weight(28, 10), 1.0f - 9.0f / 16.0f);
  // At or beyond the radius: not covered.
  EXPECT_EQ(map.id(15, 14), 0);
  EXPECT_EQ(map.weight(15, 14), 0.0f);
  EXPECT_EQ(map.id(0, 0), 0);
}

TEST(Rasterize, SinglePointIsADisc) {
  const StrokeMap map = rasterize({line(io::StrokeType::kConstantReflectance, {{3, 3}}, 2.0f)}, 8, 8);
  EXPECT_EQ(map.pixel_counts()[0], 9u);  // distance < 2: the 3x3 block (corners at sqrt(2))
  EXPECT_FLOAT_EQ(map.weight(4, 4), 0.5f);
}

TEST(Rasterize, LaterStrokeWinsWhereStronger) {
  io::Stroke recolour = line(io::StrokeType::kRecolor, {{10, 5}}, 3.0f);
  recolour.color = {0.2f, 0.4f, 0.6f};
  const StrokeMap map = rasterize({line(io::StrokeType::kConstantShading, {{6, 5}}, 3.0f), recolour}, 16, 10);
  ASSERT_EQ(map.constraints.size(), 2u);
  EXPECT_EQ(map.constraints[1].type, io::StrokeType::kRecolor);
  EXPECT_TRUE(map.constraints[1].color.isApprox(Eigen::Vector3f(0.2f, 0.4f, 0.6f)));
  EXPECT_EQ(map.id(6, 5), 1);
  EXPECT_EQ(map.id(10, 5), 2);
  EXPECT_EQ(map.id(8, 5), 2);  // equal weight: the later stroke
}

TEST(Rasterize, ScribblePixelsFadeInFromTheirBoundary) {
  io::Stroke scribble;
  scribble.type = io::StrokeType::kConstantShading;
  for (int y = 2; y < 9; ++y)
    for (int x = 2; x < 9; ++x) scribble.pixels.emplace_back(x, y);
  const StrokeMap map = rasterize({scribble}, 12, 12);
  EXPECT_FLOAT_EQ(map.weight(2, 5), 0.25f);  // next to the outside: (1 / 2)^2
  EXPECT_FLOAT_EQ(map.weight(5, 5), 1.0f);
  EXPECT_EQ(map.id(1, 5), 0);
}

TEST(Rasterize, SkipsOtherFramesAndClipsToTheImage) {
  io::Stroke other = line(io::StrokeType::kConstantShading, {{2, 2}}, 2.0f);
  other.frame = 3;
  io::Stroke outside = line(io::StrokeType::kConstantShading, {{-10, -10}, {0, 0}}, 2.0f);
  const StrokeMap map = rasterize({other, outside}, 6, 6, 4);
  ASSERT_EQ(map.constraints.size(), 1u);
  EXPECT_EQ(map.id(0, 0), 1);
  EXPECT_EQ(map.id(2, 2), 0);
}

TEST(Rasterize, RejectsTooManyStrokes) {
  std::vector<io::Stroke> many(kMaxStrokes + 1, line(io::StrokeType::kConstantShading, {{1, 1}}, 1.0f));
  EXPECT_THROW(rasterize(many, 4, 4), InvalidArgument);
}

TEST(Downsample, KeepsTheStrongestStrokeOfEachBlock) {
  StrokeMap map(4, 2);
  map.constraints = {{io::StrokeType::kConstantShading, Eigen::Vector3f::Zero()},
                     {io::StrokeType::kConstantReflectance, Eigen::Vector3f::Zero()}};
  map.id(0, 0) = 1, map.weight(0, 0) = 0.4f;
  map.id(1, 0) = 2, map.weight(1, 0) = 0.3f;
  map.id(0, 1) = 2, map.weight(0, 1) = 0.3f;
  map.id(3, 1) = 1, map.weight(3, 1) = 1.0f;
  const StrokeMap half = downsample(map);
  ASSERT_EQ(half.width(), 2);
  EXPECT_EQ(half.id(0, 0), 2);  // 0.6 beats 0.4
  EXPECT_FLOAT_EQ(half.weight(0, 0), 0.15f);
  EXPECT_EQ(half.id(1, 0), 1);
  EXPECT_FLOAT_EQ(half.weight(1, 0), 0.25f);
}

}  // namespace
}  // namespace intrinsic::strokes
