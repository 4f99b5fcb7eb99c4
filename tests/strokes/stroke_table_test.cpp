#include "intrinsic/strokes/stroke_table.hpp"

#include <string>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic::strokes {
namespace {

StrokeConstraint recolour(float red) { return {io::StrokeType::kRecolor, Eigen::Vector3f(red, 0.5f, 0.25f)}; }

TEST(StrokeTable, GivesIdsInOrderFromOne) {
  StrokeTable table;
  EXPECT_TRUE(table.empty());
  EXPECT_EQ(table.add({io::StrokeType::kConstantShading, Eigen::Vector3f::Zero()}), 1);
  EXPECT_EQ(table.add(recolour(0.75f)), 2);
  EXPECT_EQ(table.add({io::StrokeType::kConstantReflectance, Eigen::Vector3f::Zero()}), 3);
  ASSERT_EQ(table.size(), 3u);
  EXPECT_EQ(table[1].type, io::StrokeType::kConstantShading);
  EXPECT_EQ(table[2].type, io::StrokeType::kRecolor);
  EXPECT_EQ(table[2].color, Eigen::Vector3f(0.75f, 0.5f, 0.25f));
  EXPECT_EQ(table[3].type, io::StrokeType::kConstantReflectance);
  // constraints() is laid out as StrokeMap::constraints: entry k - 1 for id k.
  ASSERT_EQ(table.constraints().size(), 3u);
  EXPECT_EQ(table.constraints()[1].type, io::StrokeType::kRecolor);
}

TEST(StrokeTable, RejectsIdsItDoesNotHold) {
  StrokeTable table;
  EXPECT_THROW(table[1], InvalidArgument);
  table.add(recolour(0.1f));
  table.add(recolour(0.2f));
  EXPECT_THROW(table[0], InvalidArgument);
  EXPECT_THROW(table[3], InvalidArgument);
  EXPECT_THROW(table[255], InvalidArgument);
  EXPECT_NO_THROW(table[2]);
}

TEST(StrokeTable, HoldsAtMost255StrokesAndStaysUnchangedWhenFull) {
  StrokeTable table;
  for (std::size_t k = 1; k <= kMaxStrokes; ++k) {
    EXPECT_FALSE(table.full());
    ASSERT_EQ(table.add(recolour(static_cast<float>(k) / 255.0f)), k);
  }
  EXPECT_TRUE(table.full());
  EXPECT_EQ(table.size(), 255u);
  try {
    table.add(recolour(1.0f));
    FAIL() << "the 256th stroke was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("stroke table is full"), std::string::npos) << e.what();
  }
  EXPECT_EQ(table.size(), 255u);
  EXPECT_FLOAT_EQ(table[255].color.x(), 1.0f);  // the last accepted stroke, k = 255
  EXPECT_FLOAT_EQ(table[1].color.x(), 1.0f / 255.0f);
}

}  // namespace
}  // namespace intrinsic::strokes
