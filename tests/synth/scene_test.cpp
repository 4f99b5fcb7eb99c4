#include "intrinsic/synth/scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/random.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector3f;

// The reference the hierarchy must agree with: every object tested in turn.
std::optional<std::pair<int, ShapeHit>> brute_force(const Scene& scene, const Ray& ray, float t_max = kInfinity) {
  std::optional<std::pair<int, ShapeHit>> best;
  for (std::size_t i = 0; i < scene.objects().size(); ++i) {
    const auto hit = intersect(scene.objects()[i].shape, ray, 0.0f, best ? best->second.t : t_max);
    if (hit) best = std::pair{static_cast<int>(i), *hit};
  }
  return best;
}

Ray random_ray(Random& random, const Aabb& box) {
  const Vector3f origin(static_cast<float>(random.uniform(box.min.x(), box.max.x())),
                        static_cast<float>(random.uniform(box.min.y(), box.max.y())),
                        static_cast<float>(random.uniform(0.05, box.max.z())));
  Vector3f direction(static_cast<float>(random.normal()), static_cast<float>(random.normal()),
                     static_cast<float>(random.normal()));
  return Ray{origin, direction.normalized()};
}

class PresetScenes : public ::testing::TestWithParam<bool> {
 protected:
  Scene scene_ = GetParam() ? facade_scene() : room_scene();
};

TEST_P(PresetScenes, TraceAgreesWithBruteForce) {
  Random random(3);
  Aabb box = scene_.bounds();
  box.min = box.min.cwiseMax(Vector3f(-15, -25, 0));  // the facade's ground reaches far out
  box.max = box.max.cwiseMin(Vector3f(15, 10, 12));
  for (int i = 0; i < 3000; ++i) {
    const Ray ray = random_ray(random, box);
    const auto expected = brute_force(scene_, ray);
    const auto hit = scene_.trace(ray);
    ASSERT_EQ(hit.has_value(), expected.has_value());
    if (!hit) continue;
    EXPECT_EQ(hit->object, expected->first);
    EXPECT_EQ(hit->t, expected->second.t);
    EXPECT_EQ(hit->material, scene_.objects()[static_cast<std::size_t>(hit->object)].material);
    EXPECT_LT((hit->point - ray.at(hit->t)).norm(), 1e-6f);
    // A segment ending short of the hit is free, one reaching past it is blocked.
    EXPECT_FALSE(scene_.occluded(ray, 0.0f, 0.999f * hit->t));
    EXPECT_TRUE(scene_.occluded(ray, 0.0f, 1.001f * hit->t + 1e-4f));
  }
}

TEST_P(PresetScenes, OverlapQueryFindsEveryPossibleBlocker) {
  Random random(5);
  const Aabb box = scene_.bounds();
  for (int i = 0; i < 300; ++i) {
    const Ray ray = random_ray(random, box);
    const float length = static_cast<float>(random.uniform(0.1, 5.0));
    Aabb region;
    region.extend(ray.origin);
    region.extend(ray.at(length));
    std::array<int, 256> buffer;
    const std::size_t found = scene_.objects_overlapping(region, buffer);
    ASSERT_LE(found, buffer.size());
    const std::span<const int> candidates(buffer.data(), found);
    EXPECT_EQ(scene_.occluded_by(candidates, ray, 0.0f, length), scene_.occluded(ray, 0.0f, length));
    // Everything that meets the segment is among the candidates.
    for (std::size_t k = 0; k < scene_.objects().size(); ++k) {
      if (intersect(scene_.objects()[k].shape, ray, 0.0f, length)) {
        EXPECT_NE(std::find(candidates.begin(), candidates.end(), static_cast<int>(k)), candidates.end());
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Synth, PresetScenes, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& param) { return param.param ? "facade" : "room"; });

TEST(Scene, MaterialsAndNames) {
  Scene scene;
  const int grey = scene.add_material("grey", UniformAlbedo{{0.5f, 0.5f, 0.5f}});
  const int a = scene.add_object("a", Sphere{{0, 0, 5}, 1.0f}, grey);
  const int b = scene.add("b", make_box({0, 0, 10}, {4, 4, 1}), CheckerAlbedo{});
  EXPECT_EQ(scene.find_object("b"), b);
  EXPECT_EQ(scene.find_object("c"), std::nullopt);
  EXPECT_EQ(scene.objects()[static_cast<std::size_t>(b)].material, 1);
  const auto hit = scene.trace(Ray{{0, 0, 0}, {0, 0, 1}});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->object, a);
  EXPECT_EQ(scene.albedo(*hit), Vector3f(0.5f, 0.5f, 0.5f));
  EXPECT_THROW(scene.add_object("bad", Sphere{}, 7), InvalidArgument);
  EXPECT_THROW(scene.add("bad", Sphere{{0, 0, 0}, -1.0f}, UniformAlbedo{}), InvalidArgument);
}

TEST(Scene, EmptySceneHitsNothing) {
  const Scene scene;
  EXPECT_FALSE(scene.trace(Ray{}));
  EXPECT_FALSE(scene.occluded(Ray{}, 0.0f, kInfinity));
}

}  // namespace
}  // namespace intrinsic::synth
