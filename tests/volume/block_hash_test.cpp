#include "intrinsic/volume/block_hash.hpp"

#include <random>
#include <unordered_map>

#include <gtest/gtest.h>

namespace intrinsic::volume {
namespace {

TEST(BlockHash, PackRoundTripsCoordinatesAtTheLimits) {
  const int limit = BlockHash::kCoordinateLimit;
  for (const Eigen::Vector3i& block : {Eigen::Vector3i(0, 0, 0), Eigen::Vector3i(-1, -1, -1),
                                      Eigen::Vector3i(-limit, limit - 1, 7), Eigen::Vector3i(limit - 1, -limit, -3)}) {
    ASSERT_TRUE(BlockHash::in_range(block));
    EXPECT_EQ(BlockHash::unpack(BlockHash::pack(block)), block);
    EXPECT_NE(BlockHash::pack(block), BlockHash::kEmptyKey);
  }
  EXPECT_FALSE(BlockHash::in_range({limit, 0, 0}));
  EXPECT_FALSE(BlockHash::in_range({0, -limit - 1, 0}));
}

TEST(BlockHash, AgreesWithAStandardMapThroughGrowth) {
  BlockHash hash(4);
  std::unordered_map<std::uint64_t, std::int32_t> reference;
  std::mt19937 random(7);
  std::uniform_int_distribution<int> coordinate(-40, 40);
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t key = BlockHash::pack({coordinate(random), coordinate(random), coordinate(random)});
    const auto [it, inserted] = reference.emplace(key, i);
    EXPECT_EQ(hash.insert(key, i), it->second);
    (void)inserted;
  }
  EXPECT_EQ(hash.size(), reference.size());
  EXPECT_LE(2 * hash.size(), hash.capacity());
  for (const auto& [key, value] : reference) EXPECT_EQ(hash.find(key), value);
  EXPECT_EQ(hash.find(BlockHash::pack({1000, 1000, 1000})), -1);
  hash.clear();
  EXPECT_EQ(hash.size(), 0u);
  EXPECT_EQ(hash.find(reference.begin()->first), -1);
}

}  // namespace
}  // namespace intrinsic::volume
