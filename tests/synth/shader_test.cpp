#include "intrinsic/synth/shader.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector3f;

const Vector3f kUp = Vector3f::UnitZ();

// An unbounded floor z = 0.
Scene floor_scene() {
  Scene scene;
  scene.add("floor", Plane{}, UniformAlbedo{{0.5f, 0.5f, 0.5f}});
  return scene;
}

TEST(Shader, PointLightFollowsTheInverseSquareCosineLaw) {
  const Scene scene = floor_scene();
  Lighting lighting;
  lighting.point_lights.push_back({{0, 0, 2}, {1, 1, 1}, 4.0f});
  const Shader shader(scene, lighting);
  EXPECT_NEAR(shader.shading({0, 0, 0}, kUp).x(), 1.0f, 1e-6f);  // 4 * 1 / 2^2
  // At (1, 0, 0): d^2 = 5, cos = 2 / sqrt(5).
  EXPECT_NEAR(shader.shading({1, 0, 0}, kUp).x(), 4.0f * (2.0f / std::sqrt(5.0f)) / 5.0f, 1e-6f);
  // A surface facing away gets nothing.
  EXPECT_EQ(shader.shading({0, 0, 0}, -kUp), Vector3f::Zero());
}

TEST(Shader, PointBehindAnOccluderGetsAmbientOnly) {
  Scene scene = floor_scene();
  scene.add("blocker", make_box({0, 0, 1}, {0.5f, 0.5f, 0.1f}), UniformAlbedo{});
  Lighting lighting;
  lighting.point_lights.push_back({{0, 0, 2}, {1, 1, 1}, 4.0f});
  lighting.ambient = Vector3f::Constant(0.1f);
  const Shader shader(scene, lighting);
  EXPECT_EQ(shader.shading({0, 0, 0}, kUp), Vector3f::Constant(0.1f));
  EXPECT_EQ(shader.direct({0.1f, -0.1f, 0}, kUp), Vector3f::Zero());
  // Outside the shadow the full direct term returns: the box's shadow ends at x = 0.5.
  const float d2 = 1.0f + 4.0f;
  EXPECT_NEAR(shader.direct({1, 0, 0}, kUp).x(), 4.0f * (2.0f / std::sqrt(d2)) / d2, 1e-6f);
}

TEST(Shader, SmallAreaLightTendsToAPointLightSeenAlongItsNormal) {
  const Scene scene = floor_scene();
  Lighting lighting;
  AreaLight light;  // emits toward -z
  light.centre = {0, 0, 2};
  light.u_edge = {1e-3f, 0, 0};
  light.v_edge = {0, -1e-3f, 0};
  light.intensity = 4.0f;
  light.samples_per_side = 4;
  lighting.area_lights.push_back(light);
  const Shader shader(scene, lighting);
  // At (1, 0, 0) both cosines are 2 / sqrt(5).
  EXPECT_NEAR(shader.shading({1, 0, 0}, kUp).x(), 4.0f * 0.8f / 5.0f, 1e-4f);
  // Above the emitter's plane nothing arrives.
  EXPECT_EQ(shader.shading({0, 0, 3}, -kUp), Vector3f::Zero());
}

TEST(Shader, AreaLightCastsSoftShadows) {
  Scene scene = floor_scene();
  scene.add("blocker", make_box({0, 0, 1}, {1.0f, 1.0f, 0.05f}), UniformAlbedo{});
  Lighting lighting;
  AreaLight light;
  light.centre = {0, 0, 2};
  light.u_edge = {1, 0, 0};
  light.v_edge = {0, -1, 0};
  light.intensity = 4.0f;
  light.samples_per_side = 8;
  lighting.area_lights.push_back(light);
  const Shader shader(scene, lighting);
  const Scene open = floor_scene();
  const Shader unblocked(open, lighting);
  // Under the middle of the 1 m blocker, 1 m below a 1 m light: fully shadowed (umbra).
  EXPECT_EQ(shader.direct({0, 0, 0}, kUp), Vector3f::Zero());
  // The visible fraction of the light rises monotonically through the penumbra (from the
  // blocker's edge at 0.5 to 0.5 + 1 = 1.5) and is complete beyond it.
  auto visible = [&](float x) { return shader.direct({x, 0, 0}, kUp).x() / unblocked.direct({x, 0, 0}, kUp).x(); };
  float previous = 0.0f;
  for (float x = 0.0f; x <= 1.6f; x += 0.1f) {
    EXPECT_GE(visible(x), previous - 1e-6f) << "x = " << x;
    previous = visible(x);
  }
  EXPECT_EQ(visible(0.4f), 0.0f);
  EXPECT_NEAR(visible(1.6f), 1.0f, 1e-6f);
  EXPECT_GT(visible(1.0f), 0.2f);
  EXPECT_LT(visible(1.0f), 0.8f);
}

TEST(Shader, SunIsACosineTimesIrradianceAndCastsHardShadows) {
  Scene scene = floor_scene();
  scene.add("pole", make_cylinder({5, 5, 0}, kUp, 0.2f, 3.0f), UniformAlbedo{});
  Lighting lighting;
  const float elevation = std::numbers::pi_v<float> / 6.0f;  // 30 degrees
  lighting.directional_lights.push_back(
      {Vector3f(std::cos(elevation), 0, std::sin(elevation)), {1.0f, 0.8f, 0.6f}, 2.0f, 0.0f, 1});
  const Shader shader(scene, lighting);
  const Vector3f open = shader.shading({0, 0, 0}, kUp);
  EXPECT_NEAR(open.x(), 2.0f * 0.5f, 1e-6f);
  EXPECT_NEAR(open.z(), 2.0f * 0.5f * 0.6f, 1e-6f);
  // The pole's shadow falls away from the sun (toward -x), 3 / tan(30 deg) = 5.2 m long.
  EXPECT_EQ(shader.shading({3, 5, 0}, kUp), Vector3f::Zero());
  EXPECT_EQ(shader.shading({7, 5, 0}, kUp), open);
}

TEST(Shader, UnoccludedUniformSkyGivesTheHemisphereCosineIntegral) {
  const Scene scene;  // nothing to block the sky
  Lighting lighting;
  lighting.sky.strength = 1.0f;
  lighting.sky.rings = 48;
  lighting.sky.segments = 96;
  const Shader shader(scene, lighting);
  // (1/pi) ∫ max(0, n·ω) over the upper hemisphere = (1 + n_z) / 2.
  EXPECT_NEAR(shader.shading({0, 0, 0}, kUp).x(), 1.0f, 1e-3f);
  EXPECT_NEAR(shader.shading({0, 0, 0}, Vector3f::UnitX()).x(), 0.5f, 2e-3f);
  EXPECT_NEAR(shader.shading({0, 0, 0}, -kUp).x(), 0.0f, 1e-6f);
  const Vector3f tilted = Vector3f(1, 0, 1).normalized();
  EXPECT_NEAR(shader.shading({0, 0, 0}, tilted).x(), 0.5f * (1.0f + tilted.z()), 2e-3f);
}

TEST(Shader, SkyOcclusionDarkensUnderAnOverhang) {
  Scene scene = floor_scene();
  scene.add("roof", make_box({0, 0, 1}, {20, 20, 0.1f}), UniformAlbedo{});
  Lighting lighting;
  lighting.sky.strength = 1.0f;
  const Shader shader(scene, lighting);
  EXPECT_LT(shader.shading({0, 0, 0}, kUp).x(), 0.05f);
  lighting.sky.shadows = false;
  const Shader unshadowed(scene, lighting);
  EXPECT_GT(unshadowed.shading({0, 0, 0}, kUp).x(), 0.9f);
}

TEST(Shader, WhiteLightsGiveBitIdenticalChannels) {
  Scene scene = floor_scene();
  scene.add("ball", Sphere{{0, 0, 1}, 0.5f}, UniformAlbedo{});
  Lighting lighting;
  lighting.point_lights.push_back({{1, 2, 3}, {0.7f, 0.7f, 0.7f}, 3.0f});
  AreaLight area;
  area.centre = {-1, 0, 3};
  lighting.area_lights.push_back(area);
  lighting.sky.strength = 0.3f;
  lighting.ambient = Vector3f::Constant(0.05f);
  ASSERT_TRUE(lighting.is_white());
  const Shader shader(scene, lighting);
  for (float x = -2.0f; x <= 2.0f; x += 0.25f) {
    const Vector3f s = shader.shading({x, 0.3f, 0}, kUp);
    EXPECT_EQ(s.x(), s.y());
    EXPECT_EQ(s.y(), s.z());
  }
  lighting.point_lights[0].color = {1.0f, 0.9f, 0.8f};
  EXPECT_FALSE(lighting.is_white());
}

TEST(Lighting, ValidateNamesTheField) {
  Lighting lighting;
  lighting.area_lights.resize(2);
  lighting.area_lights[1].samples_per_side = 0;
  try {
    lighting.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("area_lights[1].samples_per_side"), std::string::npos) << e.what();
  }
  Lighting sun;
  sun.directional_lights.push_back({{0, 0, 2}, {1, 1, 1}, 1.0f, 0.0f, 1});
  EXPECT_THROW(sun.validate(), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::synth
