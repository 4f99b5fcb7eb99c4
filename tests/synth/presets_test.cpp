#include "intrinsic/synth/presets.hpp"

#include <cmath>
#include <numbers>
#include <set>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "intrinsic/synth/render.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector3d;

constexpr double kDegree = std::numbers::pi / 180.0;

TEST(LookAt, CameraAxesFollowTheConventions) {
  const Rigid3d pose = look_at({1, -4, 1.5}, {1, 0, 1.5});
  const Eigen::Matrix3d r = pose.rotation();
  EXPECT_LT((r.col(2) - Vector3d(0, 1, 0)).norm(), 1e-12);   // z forward, toward the target
  EXPECT_LT((r.col(0) - Vector3d(1, 0, 0)).norm(), 1e-12);   // x right
  EXPECT_LT((r.col(1) - Vector3d(0, 0, -1)).norm(), 1e-12);  // y down
  EXPECT_LT((pose.translation() - Vector3d(1, -4, 1.5)).norm(), 1e-12);
  const Rigid3d rolled = look_at({0, 0, 0}, {0, 1, 0}, 0.1);
  EXPECT_NEAR(rolled.rotation().col(0).z(), -std::sin(0.1), 1e-12);
  EXPECT_NEAR(rolled.rotation().determinant(), 1.0, 1e-12);
}

TEST(RoomTrajectory, SmoothHandHeldMotionInsideTheRoom) {
  const std::vector<Rigid3d> poses = room_trajectory(90);
  ASSERT_EQ(poses.size(), 90u);
  double path = 0.0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Vector3d c = poses[k].translation();
    EXPECT_LT(std::abs(c.x()), 2.3);
    EXPECT_LT(std::abs(c.y()), 2.3);
    EXPECT_GT(c.z(), 1.1);
    EXPECT_LT(c.z(), 1.6);
    if (k == 0) continue;
    const Rigid3d delta = poses[k - 1].inverse() * poses[k];
    path += translation_norm(delta);
    EXPECT_LT(translation_norm(delta), 0.03) << "frame " << k;      // < 3 cm per frame at 30 Hz
    EXPECT_LT(rotation_angle(delta), 1.5 * kDegree) << "frame " << k;
  }
  EXPECT_GT(path, 0.8);  // it does move: ~0.57 m/s after easing in
  // Eased in from rest: the first step is much shorter than a later one.
  EXPECT_LT(translation_norm(poses[0].inverse() * poses[1]), 0.5 * translation_norm(poses[60].inverse() * poses[61]));
}

TEST(RoomTrajectory, AlwaysSeesTheTable) {
  const Scene scene = room_scene();
  const PinholeCamera camera = room_camera();
  const auto& table = std::get<Box>(scene.objects()[static_cast<std::size_t>(*scene.find_object("table_top"))].shape);
  for (const Rigid3d& pose : room_trajectory(600)) {  // 20 s: most of a lap around the table
    const Vector3d in_camera = pose.inverse() * table.world_from_box.translation().cast<double>();
    ASSERT_GT(in_camera.z(), 0.5);
    const Eigen::Vector2f pixel = camera.project(in_camera.cast<float>());
    EXPECT_TRUE(camera.contains(pixel)) << pixel.transpose();
  }
}

TEST(RoomTrajectory, SeededAndRepeatable) {
  const auto a = room_trajectory(5, 1), b = room_trajectory(5, 1), c = room_trajectory(5, 2);
  EXPECT_TRUE(a[4].isApprox(b[4], 0.0));
  EXPECT_FALSE(a[4].isApprox(c[4], 1e-6));
}

// Condition number of the point-to-plane ICP normal equations over a frame's points (Gelfand et
// al. 2003, "Geometrically stable sampling for the ICP algorithm": points centred and scaled to
// unit mean distance, rows [p × n, n]). A scene that lets the camera slide (two planes, one free
// direction) gives a very large number.
double icp_condition_number(const RenderedFrame& frame, const PinholeCamera& camera) {
  std::vector<std::pair<Vector3d, Vector3d>> points;
  Vector3d centroid = Vector3d::Zero();
  for (int y = 0; y < frame.depth.height(); ++y)
    for (int x = 0; x < frame.depth.width(); ++x)
      if (frame.depth(x, y) > 0.0f) {
        const Vector3d p = camera.unproject(static_cast<float>(x), static_cast<float>(y), frame.depth(x, y)).cast<double>();
        points.emplace_back(p, Vector3d(frame.normals(x, y, 0), frame.normals(x, y, 1), frame.normals(x, y, 2)));
        centroid += p;
      }
  centroid /= static_cast<double>(points.size());
  double scale = 0.0;
  for (const auto& [p, n] : points) scale += (p - centroid).norm();
  scale /= static_cast<double>(points.size());
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& [p, n] : points) {
    Eigen::Matrix<double, 6, 1> row;
    row << ((p - centroid) / scale).cross(n), n;
    h += row * row.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(h);
  return eigen.eigenvalues().maxCoeff() / eigen.eigenvalues().minCoeff();
}

TEST(RoomScene, ConstrainsPointToPlaneIcpOnEveryAxis) {
  const Scene scene = room_scene();
  const Lighting lighting = room_lighting();
  const PinholeCamera camera = room_camera(80, 60);
  const std::vector<Rigid3d> poses = room_trajectory(300);
  for (const std::size_t k : {0u, 100u, 200u, 299u}) {
    const double condition = icp_condition_number(render(scene, lighting, camera, poses[k]), camera);
    EXPECT_LT(condition, 50.0) << "frame " << k;
  }
  // The check itself: a floor and one wall alone leave the slide along their edge free.
  Scene corridor;
  corridor.add("floor", make_rectangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 20, 20), UniformAlbedo{});
  corridor.add("wall", make_rectangle({0, 2.5f, 1.3f}, {1, 0, 0}, {0, 0, 1}, 20, 2.6f), UniformAlbedo{});
  EXPECT_GT(icp_condition_number(render(corridor, lighting, camera, poses[0]), camera), 1e4);
}

TEST(RoomScene, SeedMovesThingsButKeepsTheLayout) {
  const Scene a = room_scene({1}), b = room_scene({2});
  ASSERT_EQ(a.objects().size(), b.objects().size());
  const int table = *a.find_object("table_top");
  const auto& ta = std::get<Box>(a.objects()[static_cast<std::size_t>(table)].shape);
  const auto& tb = std::get<Box>(b.objects()[static_cast<std::size_t>(table)].shape);
  EXPECT_GT((ta.world_from_box.translation() - tb.world_from_box.translation()).norm(), 1e-4f);
  EXPECT_LT((ta.world_from_box.translation() - tb.world_from_box.translation()).norm(), 0.3f);
  EXPECT_TRUE(a.find_object("color_chart").has_value());
}

TEST(FacadeViews, EachHasItsOwnLightAndSeesTheBuilding) {
  const Scene scene = facade_scene();
  const std::vector<CollectionView> views = facade_views(10);
  ASSERT_EQ(views.size(), 10u);
  const PinholeCamera camera = facade_camera(80, 60);
  std::set<std::string> names, kinds;
  for (std::size_t k = 0; k < views.size(); ++k) {
    const CollectionView& view = views[k];
    names.insert(view.name);
    kinds.insert(view.lighting_kind);
    EXPECT_NO_THROW(view.lighting.validate());
    ASSERT_EQ(view.lighting.directional_lights.size(), 1u);
    const Eigen::Vector3f sun = view.lighting.directional_lights[0].direction;
    EXPECT_GT(sun.z(), 0.0f);  // above the horizon
    EXPECT_NEAR(std::asin(sun.z()) / kDegree, view.sun_elevation_deg, 1e-3);
    const double distance = view.world_from_camera.translation().head<2>().norm();
    EXPECT_GE(distance, 16.0);
    EXPECT_LE(distance, 22.0);
    if (k > 0) {
      EXPECT_GT((sun - views[k - 1].lighting.directional_lights[0].direction).norm(), 0.05f);
    }
    const RenderedFrame f = render(scene, view.lighting, camera, view.world_from_camera);
    // Most of each photo is surface, and a good part of it the facade (y = 0 plus its reliefs).
    int surface = 0, on_facade = 0;
    for (int y = 0; y < f.depth.height(); ++y)
      for (int x = 0; x < f.depth.width(); ++x) {
        if (f.depth(x, y) <= 0.0f) continue;
        ++surface;
        const Vector3d p = view.world_from_camera *
                           camera.unproject(static_cast<float>(x), static_cast<float>(y), f.depth(x, y)).cast<double>();
        on_facade += p.y() > -0.7 && p.y() < 0.01 && std::abs(p.x()) < 7.4 && p.z() > 0.01;
      }
    const int pixels = static_cast<int>(f.depth.pixel_count());
    EXPECT_GT(surface, 7 * pixels / 10) << view.name;
    EXPECT_GT(on_facade, pixels / 4) << view.name;
  }
  EXPECT_EQ(names.size(), 10u);
  EXPECT_EQ(*names.begin(), "view_00");
  EXPECT_EQ(kinds, (std::set<std::string>{"morning", "noon", "afternoon", "sunset", "overcast"}));
}

}  // namespace
}  // namespace intrinsic::synth
