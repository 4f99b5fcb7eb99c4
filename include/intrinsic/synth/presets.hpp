#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/synth/lighting.hpp"
#include "intrinsic/synth/scene.hpp"

namespace intrinsic::synth {

// Ready-made scenes. World frame: right-handed, z up, metres (as the shared Blender data).
// The same seed gives the same scene, lighting and camera poses.

// ---- Room: an indoor scene for RGB-D sequences -------------------------------------------
// A closed room [-2.5, 2.5] x [-2.5, 2.5] x [0, 2.6] with a textured floor, walls (one striped,
// one plastered, a poster), skirting boards, a table with a 24-patch colour chart on it, boxes
// (axis-aligned and turned), spheres and cylinders (upright and lying), so that surfaces face
// every axis for point-to-plane ICP. Two ceiling area lights (soft shadows), one point light
// (a hard shadow) and ambient.
struct RoomOptions {
  std::uint64_t seed = 0;
  // false (default): white lights, so the shading is exactly grey; true: warm key, orange fill.
  bool colored_lights = false;
};
Scene room_scene(const RoomOptions& options = {});
Lighting room_lighting(const RoomOptions& options = {});
// fx = fy = 525 at 640x480 (the TUM / Kinect camera); other sizes keep square pixels, the
// principal point at the image centre and the focal length in proportion to the width.
PinholeCamera room_camera(int width = 640, int height = 480);
// A smooth hand-held-like path (camera-to-world poses, camera x right, y down, z forward):
// the camera circles the table at walking pace (eased in from rest, ~2 cm and < 1 degree per
// frame at 30 Hz) with low-frequency jitter of position, look-at point and roll; it stays
// inside the room and looks at the table. `frames` poses at `frame_rate` Hz.
std::vector<Rigid3d> room_trajectory(int frames, std::uint64_t seed = 0, double frame_rate = 30.0);

// ---- Facade: an outdoor courtyard for photo collections -----------------------------------
// A three-storey building whose front is the plane y = 0 facing -y (ground z = 0): painted
// plaster, pilasters, string courses, a cornice, windows with sills and lintels, an arcade
// (columns under a roof slab), a side wing with a brick-like pattern, free-standing columns,
// a fountain, a sculpture, crates and a colour chart on a stand, on a paved ground.
struct FacadeOptions {
  std::uint64_t seed = 0;
};
Scene facade_scene(const FacadeOptions& options = {});
// fx = fy = 760 at 640x480; other sizes as room_camera.
PinholeCamera facade_camera(int width = 640, int height = 480);

// One photo of a collection: where it was taken from and under which light.
struct CollectionView {
  std::string name;  // "view_00", ...
  Rigid3d world_from_camera = Rigid3d::Identity();
  Lighting lighting;
  // "morning", "noon", "afternoon", "sunset" or "overcast"
  std::string lighting_kind;
  // The sun (directional_lights[0]) as elevation and azimuth in degrees; azimuth from the
  // facade normal (-y) toward +x.
  double sun_elevation_deg = 0.0;
  double sun_azimuth_deg = 0.0;
};
// `count` views on an arc in front of the facade, 16–22 m away, ordered along the arc, each
// with its own sun (direction, colour, strength, softness) and sky, cycling through the five
// lighting kinds.
std::vector<CollectionView> facade_views(int count, std::uint64_t seed = 0);

// The camera-to-world pose of a camera at `eye` looking at `target`, rolled by `roll` radians
// about its viewing axis, with world +z up (camera y points down in the image).
Rigid3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll = 0.0);

}  // namespace intrinsic::synth
