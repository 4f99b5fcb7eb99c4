#include "intrinsic/synth/geometry.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

constexpr float kTol = 1e-5f;

Ray ray(const Vector3f& origin, const Vector3f& direction) { return Ray{origin, direction.normalized()}; }

void expect_near(const Vector3f& a, const Vector3f& b, float tol = kTol) {
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), tol) << "got " << a.transpose() << ", expected " << b.transpose();
}

TEST(Sphere, HeadOnHitIsRadiusShort) {
  const Sphere sphere{{0, 0, 0}, 1.0f};
  const auto hit = intersect(sphere, ray({0, 0, -5}, {0, 0, 1}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 4.0f, kTol);
  expect_near(hit->normal, {0, 0, -1});
}

TEST(Sphere, OffAxisHitMatchesHandComputedChord) {
  // x = 0.6 meets the unit sphere at z = -sqrt(1 - 0.36) = -0.8.
  const Sphere sphere{{0, 0, 0}, 1.0f};
  const auto hit = intersect(sphere, ray({0.6f, 0, -5}, {0, 0, 1}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 4.2f, kTol);
  expect_near(hit->normal, {0.6f, 0, -0.8f});
  EXPECT_NEAR(hit->uv.x(), 0.0f, kTol);                 // longitude atan2(0, 0.6) = 0
  EXPECT_NEAR(hit->uv.y(), std::acos(-0.8f), kTol);     // colatitude from +z, radius 1
}

TEST(Sphere, FarSphereKeepsPrecision) {
  // 30 m away with a 0.3 m radius: t = 30 - 0.3 to well under a millimetre.
  const Sphere sphere{{30, 0, 0}, 0.3f};
  const auto hit = intersect(sphere, ray({0, 0, 0}, {1, 0, 0}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 29.7f, 1e-5f);
}

TEST(Sphere, FromInsideHitsTheFarSideFacingTheOrigin) {
  const Sphere sphere{{0, 0, 0}, 1.0f};
  const auto hit = intersect(sphere, ray({0, 0, 0}, {1, 0, 0}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 1.0f, kTol);
  expect_near(hit->normal, {-1, 0, 0});
}

TEST(Sphere, MissesAndRespectsTheRange) {
  const Sphere sphere{{0, 0, 0}, 1.0f};
  EXPECT_FALSE(intersect(sphere, ray({1.01f, 0, -5}, {0, 0, 1})));
  EXPECT_FALSE(intersect(sphere, ray({0, 0, -5}, {0, 0, 1}), 0.0f, 3.9f));
  EXPECT_FALSE(intersect(sphere, ray({0, 0, 5}, {0, 0, 1})));  // behind the origin
}

TEST(Box, AxisAlignedFaceAndUv) {
  const Box box = make_box({1, 2, 3}, {2, 4, 6});
  const auto hit = intersect(box, ray({1, 2, -10}, {0, 0, 1}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 10.0f, kTol);  // the face z = 3 - 3 = 0
  expect_near(hit->normal, {0, 0, -1});
  // A face normal to z: uv = (x + hx, y + hy) in box coordinates.
  EXPECT_NEAR(hit->uv.x(), 1.0f, kTol);
  EXPECT_NEAR(hit->uv.y(), 2.0f, kTol);
}

TEST(Box, ObliqueHitOnTheSideFace) {
  // From (-5, 2, 3) along (4, 1, 0)/sqrt(17): x = 0 after 5 sqrt(17) / 4, where y = 3.25 <= 4.
  const Box box = make_box({1, 2, 3}, {2, 4, 6});
  const auto hit = intersect(box, ray({-5, 2, 3}, {4, 1, 0}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 5.0f * std::sqrt(17.0f) / 4.0f, kTol);
  expect_near(hit->normal, {-1, 0, 0});
  // The same start along (2, 1, 0) leaves the y range (y = 4.5 at x = 0) and passes above.
  EXPECT_FALSE(intersect(box, ray({-5, 2, 3}, {2, 1, 0})));
}

TEST(Box, YawTurnsTheLongAxis) {
  const Box box = make_box({0, 0, 0}, {2.0f, 0.5f, 0.5f}, 0.5f * std::numbers::pi_v<float>);
  const auto along_y = intersect(box, ray({0, -5, 0}, {0, 1, 0}));
  ASSERT_TRUE(along_y);
  EXPECT_NEAR(along_y->t, 4.0f, kTol);  // the long half-extent 1 now lies along y
  expect_near(along_y->normal, {0, -1, 0});
  const auto along_x = intersect(box, ray({-5, 0, 0}, {1, 0, 0}));
  ASSERT_TRUE(along_x);
  EXPECT_NEAR(along_x->t, 4.75f, kTol);
}

TEST(Box, FromInsideHitsTheExitFace) {
  const Box box = make_box({0, 0, 0}, {2, 2, 2});
  const auto hit = intersect(box, ray({0, 0, 0}, {1, 0, 0}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 1.0f, kTol);
  expect_near(hit->normal, {-1, 0, 0});
}

TEST(Cylinder, SideHitAndUv) {
  const Cylinder cylinder = make_cylinder({0, 0, 0}, {0, 0, 1}, 1.0f, 2.0f);
  const auto hit = intersect(cylinder, ray({-5, 0, 1}, {1, 0, 0}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 4.0f, kTol);
  expect_near(hit->normal, {-1, 0, 0});
  EXPECT_NEAR(std::abs(hit->uv.x()), std::numbers::pi_v<float>, kTol);  // radius * atan2(0, -1)
  EXPECT_NEAR(hit->uv.y(), 1.0f, kTol);                                 // z + half_height
}

TEST(Cylinder, ObliqueSideHit) {
  // Along (1, 0, 0.1): x = -1 after 4 sqrt(1.01), at z = 1.4, inside [0, 2].
  const Cylinder cylinder = make_cylinder({0, 0, 0}, {0, 0, 1}, 1.0f, 2.0f);
  const auto hit = intersect(cylinder, ray({-5, 0, 1}, {1, 0, 0.1f}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 4.0f * std::sqrt(1.01f), kTol);
  expect_near(hit->normal, {-1, 0, 0});
}

TEST(Cylinder, CapHitAndMissAbove) {
  const Cylinder cylinder = make_cylinder({0, 0, 0}, {0, 0, 1}, 1.0f, 2.0f);
  const auto cap = intersect(cylinder, ray({0.5f, 0, 5}, {0, 0, -1}));
  ASSERT_TRUE(cap);
  EXPECT_NEAR(cap->t, 3.0f, kTol);
  expect_near(cap->normal, {0, 0, 1});
  EXPECT_NEAR(cap->uv.x(), 0.5f, kTol);
  EXPECT_NEAR(cap->uv.y(), 0.0f, kTol);
  EXPECT_FALSE(intersect(cylinder, ray({-5, 0, 2.5f}, {1, 0, 0})));
  EXPECT_FALSE(intersect(cylinder, ray({1.2f, 0, 5}, {0, 0, -1})));
}

TEST(Cylinder, LyingAlongX) {
  const Cylinder cylinder = make_cylinder({0, 0, 0}, {1, 0, 0}, 0.5f, 2.0f);
  const auto top = intersect(cylinder, ray({1, 0, 5}, {0, 0, -1}));
  ASSERT_TRUE(top);
  EXPECT_NEAR(top->t, 4.5f, kTol);
  expect_near(top->normal, {0, 0, 1});
  const auto end = intersect(cylinder, ray({5, 0, 0}, {-1, 0, 0}));
  ASSERT_TRUE(end);
  EXPECT_NEAR(end->t, 3.0f, kTol);  // the cap at x = 2
  expect_near(end->normal, {1, 0, 0});
}

TEST(Plane, BoundedRectangleIsTwoSided) {
  const Plane plane = make_rectangle({0, 0, 1}, {1, 0, 0}, {0, 1, 0}, 2.0f, 2.0f);
  const auto above = intersect(plane, ray({0.5f, 0.5f, 3}, {0, 0, -1}));
  ASSERT_TRUE(above);
  EXPECT_NEAR(above->t, 2.0f, kTol);
  expect_near(above->normal, {0, 0, 1});
  EXPECT_NEAR(above->uv.x(), 1.5f, kTol);  // measured from the corner (-1, -1)
  EXPECT_NEAR(above->uv.y(), 1.5f, kTol);
  const auto below = intersect(plane, ray({0.5f, 0.5f, -1}, {0, 0, 1}));
  ASSERT_TRUE(below);
  expect_near(below->normal, {0, 0, -1});
  EXPECT_FALSE(intersect(plane, ray({1.5f, 0, 3}, {0, 0, -1})));  // outside the rectangle
  EXPECT_FALSE(intersect(plane, ray({0, 0, 3}, {1, 0, 0})));      // parallel
}

TEST(Plane, UnboundedPlaneHitsEverywhereInFront) {
  const Plane plane;  // z = 0, infinite
  const auto hit = intersect(plane, ray({100, -200, 2}, {1, 1, -1}));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 2.0f * std::sqrt(3.0f), 1e-4f);
  EXPECT_FALSE(bounds(plane).is_finite());
}

TEST(Bounds, EncloseTheShapes) {
  const Aabb sphere = bounds(Sphere{{1, 2, 3}, 0.5f});
  EXPECT_LE(sphere.min.x(), 0.5f);
  EXPECT_GE(sphere.max.z(), 3.5f);
  EXPECT_LT(sphere.max.z(), 3.51f);
  // A box turned by 45 degrees spans half the diagonal.
  const Aabb turned = bounds(make_box({0, 0, 0}, {2, 2, 2}, 0.25f * std::numbers::pi_v<float>));
  EXPECT_NEAR(turned.max.x(), std::sqrt(2.0f), 1e-3f);
  const Aabb lying = bounds(make_cylinder({0, 0, 0}, {1, 0, 0}, 0.5f, 2.0f));
  EXPECT_NEAR(lying.max.x(), 2.0f, 1e-3f);
  EXPECT_NEAR(lying.max.y(), 0.5f, 1e-3f);
}

TEST(Validate, NamesTheBadField) {
  try {
    validate(Sphere{{0, 0, 0}, 0.0f});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("Sphere.radius"), std::string::npos);
  }
  Plane skew;
  skew.v_axis = Vector3f(1, 1, 0).normalized();
  EXPECT_THROW(validate(skew), InvalidArgument);
  Box flat = make_box({0, 0, 0}, {1, 0, 1});
  EXPECT_THROW(validate(flat), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::synth
