#include "intrinsic/collection/point_normals.hpp"

#include <gtest/gtest.h>

#include "collection/scene_fixture.hpp"

namespace intrinsic::collection {
namespace {

TEST(PointNormals, GroundPointsGetTheUpNormal) {
  const auto rendered = test::render_collection({});
  const PhotoCollection collection = rendered.collection({0});
  const std::vector<Eigen::Vector3f> normals = estimate_normals(collection);
  ASSERT_EQ(normals.size(), collection.points.size());
  int checked = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const Eigen::Vector3f& p = collection.points[i];
    // Away from the box, all 16 neighbours lie on the ground.
    if (p.z() != 0.0f || p.head<2>().cwiseAbs().maxCoeff() < 1.5f) continue;
    EXPECT_GT(normals[i].z(), 0.9999f) << i;  // oriented toward the cameras (all above)
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(PointNormals, OrientationFollowsTheCameras) {
  // Points on the plane x = 0 seen from +x get +x, whatever PCA's sign.
  PhotoCollection collection;
  CollectionPhoto photo;
  photo.camera = {8, 8, 4.0f, 4.0f, 3.5f, 3.5f};
  photo.radiance = ImageF(8, 8, 3, 0.5f);
  photo.world_from_camera = test::look_at({5.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  collection.photos.push_back(photo);
  for (int y = -2; y <= 2; ++y)
    for (int z = -2; z <= 2; ++z) {
      collection.points.emplace_back(0.0f, 0.1f * y, 0.1f * z);
      collection.observations.push_back({{0, 0}});
    }
  collection.decomposed = {0};
  const auto normals = estimate_normals(collection, {.neighbours = 8});
  for (const auto& n : normals) EXPECT_NEAR(n.x(), 1.0f, 1e-5f);
}

TEST(PointNormals, NearestNeighboursAreExactAndStartWithThePoint) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 50; ++i) points.emplace_back(static_cast<float>(i * i % 17), static_cast<float>(i % 7), 0.5f * i);
  const auto neighbours = nearest_neighbours(points, 5);
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(neighbours[i].size(), 5u);
    EXPECT_EQ(neighbours[i][0], static_cast<int>(i));
    // Brute force: the 5th distance is the 5th smallest.
    std::vector<float> d;
    for (const auto& q : points) d.push_back((q - points[i]).squaredNorm());
    std::sort(d.begin(), d.end());
    EXPECT_FLOAT_EQ((points[neighbours[i][4]] - points[i]).squaredNorm(), d[4]);
  }
}

}  // namespace
}  // namespace intrinsic::collection
