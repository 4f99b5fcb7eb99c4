#include "intrinsic/strokes/brush.hpp"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/volume/raycast.hpp"
#include "plane_volume.hpp"

namespace intrinsic::strokes {
namespace {

using test::voxels_of;
using test::plane_camera;

volume::TsdfVolume grey_plane() {
  return test::plane_volume([](int) { return Eigen::Vector3f(0.5f, 0.4f, 0.3f); });
}

io::Stroke dot(float x, float y, float radius_px) {
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantReflectance;
  stroke.points = {{x, y}};
  stroke.radius_px = radius_px;
  return stroke;
}

TEST(PaintStroke, MarksTheSurfaceVoxelsInTheBrushSphere) {
  volume::TsdfVolume volume = grey_plane();
  const PinholeCamera camera = plane_camera();
  const volume::RaycastResult view = volume::raycast(volume, camera, Rigid3f::Identity());
  ASSERT_NEAR(view.depth(80, 60), 1.0f, 1e-3f);

  const BrushSummary summary = paint_stroke(volume, dot(80, 60, 6.0f), 1, view.depth, camera, Rigid3f::Identity());
  EXPECT_EQ(summary.surface_points, 1);
  EXPECT_EQ(summary.missed_points, 0);
  const std::set<std::int64_t> marked = voxels_of(volume, 1);
  EXPECT_EQ(summary.voxels, static_cast<std::int64_t>(marked.size()));
  // The sphere of radius 6 px * 1 m / 120 px = 0.05 m around the back-projected centre.
  const Eigen::Vector3f centre = camera.unproject(80.0f, 60.0f, view.depth(80, 60));
  const float reach = 0.05f + 0.5f * std::sqrt(3.0f) * volume.voxel_size();
  for (const std::int64_t i : marked) {
    const Eigen::Vector3f at = volume.voxel_center(volume.voxel_coordinates(i));
    EXPECT_LE((at - centre).norm(), reach) << at.transpose();
    EXPECT_TRUE(test::is_surface_voxel(volume, i));
  }
  // The band holds 4 layers of voxels (centres 0.985 .. 1.015 m); a disc of radius 5 cm covers
  // about pi 5^2 = 78 voxel columns of them, fewer in the outer layers.
  EXPECT_GT(marked.size(), 200u);
  EXPECT_LT(marked.size(), 4u * 100u);

  // Seen again, the stroke covers the disc on the surface: ids within 5 px of the centre, none
  // beyond 8 px.
  const volume::RaycastResult after = volume::raycast(volume, camera, Rigid3f::Identity());
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      const float r = std::hypot(static_cast<float>(x - 80), static_cast<float>(y - 60));
      if (r <= 5.0f) {
        EXPECT_EQ(after.stroke_id(x, y), 1) << x << "," << y;
      } else if (r >= 8.0f) {
        EXPECT_EQ(after.stroke_id(x, y), 0) << x << "," << y;
      }
    }
}

TEST(PaintStroke, SamplesAPolylineEveryHalfPixelAndCountsMissedSamples) {
  volume::TsdfVolume volume = grey_plane();
  const PinholeCamera camera = plane_camera();
  ImageF depth = volume::raycast(volume, camera, Rigid3f::Identity()).depth;
  for (int x = 0; x < camera.width; ++x) depth(x, 30) = 0.0f;  // a row without depth
  io::Stroke line = dot(20, 60, 2.0f);
  line.points.emplace_back(30, 60);  // 10 px: 20 half-pixel steps and the end, 21 samples
  BrushSummary summary = paint_stroke(volume, line, 1, depth, camera, Rigid3f::Identity());
  EXPECT_EQ(summary.surface_points, 21);
  EXPECT_EQ(summary.missed_points, 0);
  EXPECT_GT(summary.voxels, 0);

  io::Stroke missed;
  missed.pixels = {{10, 30}, {11, 30}, {12, 31}};  // the first two have no depth
  summary = paint_stroke(volume, missed, 2, depth, camera, Rigid3f::Identity());
  EXPECT_EQ(summary.missed_points, 2);
  EXPECT_EQ(summary.surface_points, 1);
  // A point outside the view has no depth either.
  summary = paint_stroke(volume, dot(-5, 60, 2.0f), 3, depth, camera, Rigid3f::Identity());
  EXPECT_EQ(summary.missed_points, 1);
  EXPECT_EQ(summary.voxels, 0);
  EXPECT_TRUE(voxels_of(volume, 3).empty());
}

TEST(PaintStroke, ASphereSmallerThanAVoxelMarksTheVoxelHoldingItsCentre) {
  volume::TsdfVolume volume = grey_plane();
  const PinholeCamera camera = plane_camera();
  const ImageF depth = volume::raycast(volume, camera, Rigid3f::Identity()).depth;
  io::Stroke pixel;
  pixel.pixels = {{100, 70}};  // half a pixel's footprint: 0.4 cm, under half a voxel
  const BrushSummary summary = paint_stroke(volume, pixel, 1, depth, camera, Rigid3f::Identity());
  EXPECT_EQ(summary.voxels, 1);
  const Eigen::Vector3f centre = camera.unproject(100.0f, 70.0f, depth(100, 70));
  EXPECT_EQ(voxels_of(volume, 1), std::set<std::int64_t>{volume.find_voxel(volume.voxel_containing(centre))});
}

TEST(PaintStroke, ALaterStrokeOverwritesAnEarlierOne) {
  volume::TsdfVolume volume = grey_plane();
  const PinholeCamera camera = plane_camera();
  const ImageF depth = volume::raycast(volume, camera, Rigid3f::Identity()).depth;
  paint_stroke(volume, dot(80, 60, 6.0f), 1, depth, camera, Rigid3f::Identity());
  const std::set<std::int64_t> first = voxels_of(volume, 1);
  const BrushSummary second = paint_stroke(volume, dot(86, 60, 6.0f), 2, depth, camera, Rigid3f::Identity());
  const std::set<std::int64_t> now_first = voxels_of(volume, 1), now_second = voxels_of(volume, 2);
  EXPECT_EQ(static_cast<std::int64_t>(now_second.size()), second.voxels);
  // The overlap went to the second stroke; the rest of the first is as it was.
  std::set<std::int64_t> expected_first;
  for (const std::int64_t i : first)
    if (!now_second.count(i)) expected_first.insert(i);
  EXPECT_LT(expected_first.size(), first.size());
  EXPECT_EQ(now_first, expected_first);
}

TEST(PaintStroke, RejectsBadArguments) {
  volume::TsdfVolume volume = grey_plane();
  const PinholeCamera camera = plane_camera();
  const ImageF depth(camera.width, camera.height, 1, 1.0f);
  EXPECT_THROW(paint_stroke(volume, dot(80, 60, 6.0f), 0, depth, camera, Rigid3f::Identity()), InvalidArgument);
  EXPECT_THROW(paint_stroke(volume, dot(80, 60, 6.0f), 1, ImageF(10, 10, 1, 1.0f), camera, Rigid3f::Identity()),
               InvalidArgument);
  volume::VolumeOptions bare = test::plane_options();
  bare.attributes = false;
  volume::TsdfVolume geometry_only(bare);
  EXPECT_THROW(paint_stroke(geometry_only, dot(80, 60, 6.0f), 1, depth, camera, Rigid3f::Identity()), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::strokes
