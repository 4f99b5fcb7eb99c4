#include "intrinsic/synth/render.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "intrinsic/core/parallel.hpp"
#include "intrinsic/synth/presets.hpp"
#include "support/test_support.hpp"

namespace intrinsic::synth {
namespace {

using test::bit_identical;

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr int kWidth = 160, kHeight = 120;

struct Shot {
  const char* name;
  Scene scene;
  Lighting lighting;
  PinholeCamera camera;
  Rigid3d pose;
};

Shot room() {
  return {"room", room_scene(), room_lighting(), room_camera(kWidth, kHeight), room_trajectory(1)[0]};
}

Shot facade() {
  const CollectionView view = facade_views(5)[2];
  return {"facade", facade_scene(), view.lighting, facade_camera(kWidth, kHeight), view.world_from_camera};
}

TEST(Render, ImageIsAlbedoTimesShading) {
  for (const Shot& s : {room(), facade()}) {
    const RenderedFrame f = render(s.scene, s.lighting, s.camera, s.pose);
    int surface = 0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        if (f.depth(x, y) > 0.0f) {
          ++surface;
          for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(f.image(x, y, c), f.albedo(x, y, c) * f.shading(x, y, c), 1e-5f) << s.name << " " << x << "," << y;
          EXPECT_GT(f.object_id(x, y), 0);
        } else {
          // Sky: the background radiance, no albedo, no shading, no id.
          const Vector3f sky = s.lighting.background(camera_ray(s.camera, s.pose, Vector2d(x, y)).direction);
          for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(f.image(x, y, c), sky[c]);
            EXPECT_EQ(f.albedo(x, y, c), 0.0f);
            EXPECT_EQ(f.shading(x, y, c), 0.0f);
          }
          EXPECT_EQ(f.object_id(x, y), 0);
        }
      }
    }
    EXPECT_GT(surface, kWidth * kHeight / 2) << s.name;
  }
}

TEST(Render, BitIdenticalForAnyThreadCount) {
  for (const Shot& s : {room(), facade()}) {
    RenderedFrame reference;
    {
      const ScopedThreadCount one(1);
      reference = render(s.scene, s.lighting, s.camera, s.pose);
    }
    for (const int threads : {2, 3}) {
      const ScopedThreadCount scoped(threads);
      const RenderedFrame f = render(s.scene, s.lighting, s.camera, s.pose);
      EXPECT_TRUE(bit_identical(f.image, reference.image)) << s.name << " threads " << threads;
      EXPECT_TRUE(bit_identical(f.albedo, reference.albedo));
      EXPECT_TRUE(bit_identical(f.shading, reference.shading));
      EXPECT_TRUE(bit_identical(f.depth, reference.depth));
      EXPECT_TRUE(bit_identical(f.normals, reference.normals));
      EXPECT_TRUE(bit_identical(f.object_id, reference.object_id));
      EXPECT_TRUE(bit_identical(f.material_id, reference.material_id));
    }
  }
}

TEST(Render, LayersDescribeTheSurfaceAtThePixelCentre) {
  const Shot s = room();
  const RenderedFrame f = render(s.scene, s.lighting, s.camera, s.pose);
  const Shader shader(s.scene, s.lighting);
  const Rigid3d camera_from_world = s.pose.inverse();
  for (int y = 0; y < kHeight; y += 7) {
    for (int x = 0; x < kWidth; x += 7) {
      const SurfaceSample sample = sample_pixel(shader, s.camera, s.pose, Vector2d(x, y));
      ASSERT_TRUE(sample.hit);
      EXPECT_EQ(sample.depth, f.depth(x, y));
      EXPECT_EQ(sample.object + 1, f.object_id(x, y));
      EXPECT_EQ(sample.material + 1, f.material_id(x, y));
      // Depth is the point's z in the camera frame, and the point projects back to the pixel.
      const Vector3d in_camera = camera_from_world * sample.point.cast<double>();
      EXPECT_NEAR(in_camera.z(), f.depth(x, y), 1e-5 * in_camera.z());
      EXPECT_NEAR(s.camera.fx * in_camera.x() / in_camera.z() + s.camera.cx, x, 1e-3);
      EXPECT_NEAR(s.camera.fy * in_camera.y() / in_camera.z() + s.camera.cy, y, 1e-3);
      // Normals: unit length, in the camera frame, facing the camera.
      const Vector3f n(f.normals(x, y, 0), f.normals(x, y, 1), f.normals(x, y, 2));
      EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
      EXPECT_LT(n.cast<double>().dot(in_camera), 0.0);
    }
  }
}

TEST(Render, WhiteRoomLightsGiveGreyShading) {
  const Shot s = room();
  ASSERT_TRUE(s.lighting.is_white());
  const RenderedFrame f = render(s.scene, s.lighting, s.camera, s.pose);
  for (std::size_t i = 0; i < f.shading.pixel_count(); ++i) {
    ASSERT_EQ(f.shading.data()[3 * i], f.shading.data()[3 * i + 1]);
    ASSERT_EQ(f.shading.data()[3 * i], f.shading.data()[3 * i + 2]);
  }
  RoomOptions coloured;
  coloured.colored_lights = true;
  const RenderedFrame warm = render(s.scene, room_lighting(coloured), s.camera, s.pose);
  EXPECT_GT(warm.shading(kWidth / 2, kHeight / 2, 0), warm.shading(kWidth / 2, kHeight / 2, 2));
}

// A depth pixel of frame i, back-projected with frame i's pose and moved into frame j, lands on
// frame j's surface: the per-ray query at the exact re-projected sub-pixel position finds the
// same depth within 1e-3 m, unless a nearer surface hides the point in frame j.
TEST(Render, DepthReprojectsBetweenFramesWithTheGroundTruthPoses) {
  const Scene scene = room_scene();
  const Lighting lighting = room_lighting();
  const PinholeCamera camera = room_camera(kWidth, kHeight);
  const std::vector<Rigid3d> poses = room_trajectory(31);
  const Shader shader(scene, lighting);
  for (const auto& [i, j] : {std::pair{0, 10}, std::pair{10, 30}, std::pair{30, 0}}) {
    const RenderedFrame frame = render(scene, lighting, camera, poses[static_cast<std::size_t>(i)]);
    const Rigid3d j_from_i = poses[static_cast<std::size_t>(j)].inverse() * poses[static_cast<std::size_t>(i)];
    int in_view = 0, matched = 0, occluded = 0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const float z = frame.depth(x, y);
        ASSERT_GT(z, 0.0f);  // the room is closed
        const Vector3d in_j = j_from_i * camera.unproject(static_cast<float>(x), static_cast<float>(y), z).cast<double>();
        const Vector2d pixel(camera.fx * in_j.x() / in_j.z() + camera.cx, camera.fy * in_j.y() / in_j.z() + camera.cy);
        if (in_j.z() <= 0.0 || !camera.contains(pixel.cast<float>())) continue;
        ++in_view;
        const SurfaceSample seen = sample_pixel(shader, camera, poses[static_cast<std::size_t>(j)], pixel);
        ASSERT_TRUE(seen.hit);
        if (std::abs(seen.depth - in_j.z()) <= 1e-3) {
          ++matched;
          EXPECT_EQ(seen.object + 1, frame.object_id(x, y));
        } else {
          // Never farther: nothing can see through the surface the point lies on.
          EXPECT_LT(seen.depth, in_j.z()) << i << "->" << j << " at " << x << "," << y;
          ++occluded;
        }
      }
    }
    EXPECT_GT(in_view, kWidth * kHeight / 3) << i << "->" << j;
    EXPECT_GT(matched, 0.8 * in_view) << i << "->" << j << ": " << occluded << " occluded";
  }
}

}  // namespace
}  // namespace intrinsic::synth
