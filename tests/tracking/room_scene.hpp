#pragma once

// The synthetic scene the tracking tests share: the inside of a 3 x 3 x 2.5 m room with balls
// on the floor and against a wall, so that every view constrains all six degrees of freedom.

#include "support/analytic_scene.hpp"

namespace intrinsic::tracking::test_scene {

inline intrinsic::test::AnalyticScene room() {
  intrinsic::test::AnalyticScene scene;
  scene.add_plane({0.0f, 0.0f, 1.0f}, 0.0f);
  scene.add_plane({0.0f, 0.0f, 1.0f}, 2.5f);
  scene.add_plane({1.0f, 0.0f, 0.0f}, -1.5f);
  scene.add_plane({1.0f, 0.0f, 0.0f}, 1.5f);
  scene.add_plane({0.0f, 1.0f, 0.0f}, -1.5f);
  scene.add_plane({0.0f, 1.0f, 0.0f}, 1.5f);
  scene.add_sphere({-0.6f, 0.9f, 0.35f}, 0.35f);
  scene.add_sphere({0.5f, 1.2f, 1.1f}, 0.25f);
  scene.add_sphere({0.9f, 0.4f, 0.2f}, 0.2f);
  return scene;
}

// Looking into the corner of the room at +x +y.
inline Rigid3f first_pose() { return intrinsic::test::look_at({-0.4f, -0.9f, 1.3f}, {0.3f, 1.0f, 0.6f}); }

}  // namespace intrinsic::tracking::test_scene
