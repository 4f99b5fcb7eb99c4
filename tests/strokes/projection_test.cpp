#include "intrinsic/strokes/projection.hpp"

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic::strokes {
namespace {

StrokeTable two_strokes() {
  StrokeTable table;
  table.add({io::StrokeType::kConstantShading, Eigen::Vector3f::Zero()});
  table.add({io::StrokeType::kRecolor, Eigen::Vector3f(0.2f, 0.4f, 0.6f)});
  return table;
}

// A 10x10 square of id 1 at x, y in [5, 14] of a 24x20 view.
ImageU8 square_ids() {
  ImageU8 ids(24, 20, 1, 0);
  for (int y = 5; y < 15; ++y)
    for (int x = 5; x < 15; ++x) ids(x, y) = 1;
  return ids;
}

TEST(ProjectStrokes, RegionWeightsFadeInOverTwoPixels) {
  const StrokeTable table = two_strokes();
  const StrokeMap map = project_strokes(square_ids(), table);
  ASSERT_EQ(map.width(), 24);
  ASSERT_EQ(map.height(), 20);
  // w = min(1, (d / 2)^2), d the distance to the nearest pixel outside the square. On its
  // outer ring (rows and columns 5 and 14) the nearest outside pixel is 1 away: 1/4. One pixel
  // further in, it is 2 away (straight, or 2.83 diagonally): 1.
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 24; ++x) {
      const bool inside = x >= 5 && x < 15 && y >= 5 && y < 15;
      const bool ring = inside && (x == 5 || x == 14 || y == 5 || y == 14);
      EXPECT_EQ(map.id(x, y), inside ? 1 : 0) << x << "," << y;
      EXPECT_FLOAT_EQ(map.weight(x, y), !inside ? 0.0f : ring ? 0.25f : 1.0f) << x << "," << y;
    }
  EXPECT_EQ(map.pixel_counts(), (std::vector<std::size_t>{100, 0}));
}

TEST(ProjectStrokes, OtherStrokesAndTheBorderAreOutside) {
  ImageU8 ids(8, 6, 1, 0);
  // Stroke 2 fills columns 0..3 (touching the image border), stroke 1 columns 4..7.
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) ids(x, y) = x < 4 ? 2 : 1;
  const StrokeMap map = project_strokes(ids, two_strokes());
  // Pixel (2, 3): 2 from stroke 1 (x = 4), 3 from the border (x = -1, y = 6), 4 from y = -1: 1.
  EXPECT_FLOAT_EQ(map.weight(2, 3), 1.0f);
  // Pixel (3, 3) is next to stroke 1's pixel (4, 3); pixel (0, 3) next to the border.
  EXPECT_FLOAT_EQ(map.weight(3, 3), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(0, 3), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(4, 3), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(5, 2), 1.0f);
  // Corner pixel (1, 1): the border is 2 away in x and y, (-1, -1) 2.83 away: 1.
  EXPECT_FLOAT_EQ(map.weight(1, 1), 1.0f);
}

TEST(ProjectStrokes, ADiagonalOutsidePixelGivesOneHalf) {
  // The square with its pixel (6, 6) removed: (7, 7) touches it diagonally only, at sqrt(2):
  // (sqrt(2) / 2)^2 = 1/2; (7, 6) and (6, 7) are next to it: 1/4.
  ImageU8 ids = square_ids();
  ids(6, 6) = 0;
  const StrokeMap map = project_strokes(ids, two_strokes());
  EXPECT_EQ(map.id(6, 6), 0);
  EXPECT_FLOAT_EQ(map.weight(7, 7), 0.5f);
  EXPECT_FLOAT_EQ(map.weight(7, 6), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(6, 7), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(8, 8), 1.0f);  // (6, 6) is 2.83 away, the square's edge 3
  EXPECT_FLOAT_EQ(map.weight(8, 6), 1.0f);  // (6, 6) is 2 away
}

TEST(ProjectStrokes, KeepRemovesPixelsAndTheirRegionFadesThere) {
  ImageF keep(24, 20, 1, 1.0f);
  for (int y = 0; y < 20; ++y) keep(10, y) = 0.5f;  // column 10 is foreground (not > 0.5)
  const StrokeMap map = project_strokes(square_ids(), two_strokes(), keep);
  EXPECT_EQ(map.id(10, 8), 0);
  EXPECT_EQ(map.weight(10, 8), 0.0f);
  // Beside the removed column the region now ends: 1/4, and 2 away from it: 1.
  EXPECT_FLOAT_EQ(map.weight(9, 8), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(11, 8), 0.25f);
  EXPECT_FLOAT_EQ(map.weight(8, 8), 1.0f);
  EXPECT_FLOAT_EQ(map.weight(12, 8), 1.0f);
  EXPECT_EQ(map.pixel_counts()[0], 90u);
}

TEST(ProjectStrokes, ConstraintsAreTheWholeTable) {
  const StrokeTable table = two_strokes();
  const StrokeMap map = project_strokes(square_ids(), table);  // id 2 is not in view
  ASSERT_EQ(map.constraints.size(), table.constraints().size());
  for (std::size_t k = 0; k < map.constraints.size(); ++k) {
    EXPECT_EQ(map.constraints[k].type, table.constraints()[k].type);
    EXPECT_EQ(map.constraints[k].color, table.constraints()[k].color);
  }
}

TEST(ProjectStrokes, RejectsIdsBeyondTheTableAndMismatchedKeep) {
  ImageU8 ids = square_ids();
  ids(0, 0) = 3;
  EXPECT_THROW(project_strokes(ids, two_strokes()), InvalidArgument);
  EXPECT_THROW(project_strokes(square_ids(), two_strokes(), ImageF(23, 20, 1, 1.0f)), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::strokes
