#include "intrinsic/volume/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "support/analytic_scene.hpp"
#include "support/test_support.hpp"

namespace intrinsic::volume {
namespace {

using test::AnalyticScene;

// A room corner (floor and two walls) with a ball in it.
AnalyticScene corner_scene() {
  AnalyticScene scene;
  scene.add_plane({0.0f, 0.0f, 1.0f}, 0.0f);
  scene.add_plane({1.0f, 0.0f, 0.0f}, -1.0f);
  scene.add_plane({0.0f, 1.0f, 0.0f}, 1.0f);
  scene.add_sphere({-0.3f, 0.4f, 0.3f}, 0.25f);
  return scene;
}

std::vector<Rigid3f> corner_views() {
  const Eigen::Vector3f target(-0.3f, 0.3f, 0.2f);
  return {test::look_at({0.8f, -0.9f, 1.0f}, target), test::look_at({0.3f, -1.1f, 1.2f}, target),
          test::look_at({1.0f, -0.4f, 0.8f}, target)};
}

TsdfVolume fused_corner(const VolumeOptions& options = {}, const FrameAttributes& attributes = {}) {
  const AnalyticScene scene = corner_scene();
  const PinholeCamera camera = test::small_camera();
  TsdfVolume volume(options);
  for (const Rigid3f& pose : corner_views()) volume.integrate(scene.render_depth(camera, pose), camera, pose, attributes);
  return volume;
}

// Pixels whose exact depth is smooth around them and seen at less than 70 degrees from the
// surface normal: there a ray-cast is expected to match the exact depth.
std::vector<std::pair<int, int>> comparable_pixels(const ImageF& depth, const ImageF& normals,
                                                   const PinholeCamera& camera, const Rigid3f& pose) {
  std::vector<std::pair<int, int>> out;
  for (int y = 1; y + 1 < depth.height(); ++y)
    for (int x = 1; x + 1 < depth.width(); ++x) {
      const float d = depth(x, y);
      if (d <= 0.0f) continue;
      bool smooth = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) smooth = smooth && std::abs(depth(x + dx, y + dy) - d) < 0.02f * d;
      const Eigen::Vector3f ray = (pose.linear() * camera.ray(static_cast<float>(x), static_cast<float>(y))).normalized();
      const float cosine = -ray.dot(Eigen::Map<const Eigen::Vector3f>(normals.pixel(x, y)));
      if (smooth && cosine > std::cos(70.0f * 3.14159265f / 180.0f)) out.emplace_back(x, y);
    }
  return out;
}

float percentile(std::vector<float> values, double p) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(p * static_cast<double>(values.size() - 1))];
}

// Ray-cast depth, vertices and normals against the exact maps of the same view.
void expect_matches_exact(const TsdfVolume& volume, const Rigid3f& pose) {
  const AnalyticScene scene = corner_scene();
  const PinholeCamera camera = test::small_camera();
  ImageF depth, vertices, normals;
  scene.render_maps(camera, pose, depth, vertices, normals);
  const RaycastResult cast = raycast(volume, camera, pose);
  const auto pixels = comparable_pixels(depth, normals, camera, pose);
  ASSERT_GT(pixels.size(), 20000u);
  std::vector<float> depth_error, angle_error;
  std::size_t missed = 0;
  const float voxel = volume.voxel_size();
  for (const auto& [x, y] : pixels) {
    if (cast.depth(x, y) <= 0.0f) {
      ++missed;
      continue;
    }
    depth_error.push_back(std::abs(cast.depth(x, y) - depth(x, y)));
    const Eigen::Map<const Eigen::Vector3f> n(cast.normals.pixel(x, y)), exact_n(normals.pixel(x, y));
    ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
    angle_error.push_back(std::acos(std::clamp(n.dot(exact_n), -1.0f, 1.0f)) * 180.0f / 3.14159265f);
    // The vertex lies on the pixel's ray at the reported depth.
    const Eigen::Vector3f in_camera = pose.inverse() * Eigen::Map<const Eigen::Vector3f>(cast.vertices.pixel(x, y));
    ASSERT_NEAR(in_camera.z(), cast.depth(x, y), 1e-4f);
    ASSERT_NEAR(camera.project(in_camera).x(), static_cast<float>(x), 1e-2f);
    ASSERT_NEAR(camera.project(in_camera).y(), static_cast<float>(y), 1e-2f);
  }
  EXPECT_LT(static_cast<double>(missed), 0.01 * static_cast<double>(pixels.size()));
  EXPECT_LT(percentile(depth_error, 0.5), 0.05f * voxel);
  EXPECT_LT(percentile(depth_error, 0.99), 0.25f * voxel);
  // The worst pixels lie at the room's creases, where the trilinear field rounds the corner, and
  // on the ball's rim seen at 60-70 degrees, where the projective distances of the views differ.
  EXPECT_LT(percentile(depth_error, 1.0), 1.5f * voxel);
  EXPECT_LT(percentile(angle_error, 0.5), 2.0f);
  EXPECT_LT(percentile(angle_error, 0.95), 8.0f);
}

TEST(Raycast, DepthOfAnIntegratedViewMatchesTheExactDepth) {
  const TsdfVolume volume = fused_corner();
  expect_matches_exact(volume, corner_views()[0]);
}

TEST(Raycast, DepthOfANovelViewMatchesTheExactDepth) {
  const TsdfVolume volume = fused_corner();
  expect_matches_exact(volume, test::look_at({0.6f, -0.9f, 1.1f}, {-0.35f, 0.3f, 0.25f}));
}

TEST(Raycast, FloatStorageGivesTheSameSurface) {
  const TsdfVolume volume = fused_corner(VolumeOptions{.tsdf_precision = TsdfPrecision::kFloat32});
  expect_matches_exact(volume, corner_views()[1]);
}

// The first + to - crossing of the trilinear field along the pixel's ray, found by sampling it
// every tenth of a voxel from depth_min and wherever the ray crosses a face between cells (the
// field's pieces meet there, and a dip below zero at a face can be narrower than the step), every
// sample interpolated from 8 observed voxels, then bisecting; 0 when the ray meets none or first
// meets the field behind a surface.
float reference_depth(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& pose, int x, int y,
                      const RaycastOptions& options) {
  const Eigen::Vector3f ray = camera.ray(static_cast<float>(x), static_cast<float>(y));
  const float step = 0.1f * volume.voxel_size() / ray.norm();  // camera z per tenth of a voxel
  std::vector<float> samples;
  for (float z = options.depth_min; z <= options.depth_max; z += step) samples.push_back(z);
  // Cell faces lie at voxel centres: world coordinate (n + 1/2) voxel_size along each axis.
  const Eigen::Vector3f origin = pose.translation() / volume.voxel_size();
  const Eigen::Vector3f direction = pose.linear() * ray / volume.voxel_size();
  for (int a = 0; a < 3; ++a) {
    if (direction[a] == 0.0f) continue;
    const float from = origin[a] + options.depth_min * direction[a], to = origin[a] + options.depth_max * direction[a];
    for (float n = std::ceil(std::min(from, to) - 0.5f); n + 0.5f <= std::max(from, to); n += 1.0f)
      samples.push_back((n + 0.5f - origin[a]) / direction[a]);
  }
  std::sort(samples.begin(), samples.end());
  auto tsdf_at = [&](float z) { return volume.sample(pose * (z * ray), options.min_weight); };
  std::optional<float> previous;
  float previous_z = 0.0f;
  for (const float z : samples) {
    const std::optional<VoxelSample> s = tsdf_at(z);
    if (!s) {
      previous.reset();
      continue;
    }
    if (s->tsdf <= 0.0f) {
      if (!previous) return 0.0f;
      float front = previous_z, back = z;
      for (int i = 0; i < 30; ++i) {
        const float middle = 0.5f * (front + back);
        const std::optional<VoxelSample> m = tsdf_at(middle);
        (m && m->tsdf > 0.0f ? front : back) = middle;
      }
      return 0.5f * (front + back);
    }
    previous = s->tsdf;
    previous_z = z;
  }
  return 0.0f;
}

TEST(Raycast, FindsTheFirstCrossingThatADenseMarchFinds) {
  // The ray-cast looks for crossings in the surface cells alone; a dense march from the near plane
  // is the reference that nothing is skipped.
  // Compared away from silhouettes and grazing views (there the field around the rim has
  // unobserved corners, and whether a ray ends at the rim or goes on to the wall behind is a
  // matter of policy, not of skipping).
  const AnalyticScene scene = corner_scene();
  const TsdfVolume volume = fused_corner();
  const PinholeCamera camera = test::small_camera();
  const RaycastOptions options;
  // The third view is a close-up of the ball from inside the fused region: most blocks lie
  // outside its view or behind it, and rays that graze the ball go on to the walls.
  for (const Rigid3f& pose : {corner_views()[0], test::look_at({0.6f, -0.9f, 1.1f}, {-0.35f, 0.3f, 0.25f}),
                              test::look_at({0.05f, -0.15f, 0.45f}, {-0.3f, 0.4f, 0.3f})}) {
    const RaycastResult cast = raycast(volume, camera, pose, options);
    ImageF depth, vertices, normals;
    scene.render_maps(camera, pose, depth, vertices, normals);
    int compared = 0, disagreements = 0;
    for (const auto& [x, y] : comparable_pixels(depth, normals, camera, pose)) {
      if (x % 5 != 0 || y % 5 != 0) continue;
      const float expected = reference_depth(volume, camera, pose, x, y, options);
      const float found = cast.depth(x, y);
      ++compared;
      if ((expected > 0.0f) != (found > 0.0f) || std::abs(found - expected) > 0.02f * volume.voxel_size())
        ++disagreements;
    }
    ASSERT_GT(compared, 1000);
    EXPECT_EQ(disagreements, 0) << " of " << compared;
  }
}

TEST(Raycast, MinWeightIgnoresVoxelsSeenFewerTimes) {
  // The first view fused three times and the other two once: from the first view every voxel
  // around its surfaces has weight 3 or more, while voxels only the others saw have 1 or 2.
  // With min_weight 3 the rays must find what a dense march sampling with min_weight 3 finds;
  // with min_weight 6 (above every weight) nothing.
  const AnalyticScene scene = corner_scene();
  const PinholeCamera camera = test::small_camera();
  const std::vector<Rigid3f> views = corner_views();
  TsdfVolume volume;
  for (const Rigid3f& pose : {views[0], views[0], views[0], views[1], views[2]})
    volume.integrate(scene.render_depth(camera, pose), camera, pose);
  RaycastOptions options;
  options.min_weight = 6;
  EXPECT_EQ(raycast(volume, camera, views[0], options).hits, 0);
  options.min_weight = 3;
  const RaycastResult cast = raycast(volume, camera, views[0], options);
  ImageF depth, vertices, normals;
  scene.render_maps(camera, views[0], depth, vertices, normals);
  int compared = 0, disagreements = 0;
  for (const auto& [x, y] : comparable_pixels(depth, normals, camera, views[0])) {
    if (x % 5 != 0 || y % 5 != 0) continue;
    const float expected = reference_depth(volume, camera, views[0], x, y, options);
    const float found = cast.depth(x, y);
    ++compared;
    if (!(expected > 0.0f) || !(found > 0.0f) || std::abs(found - expected) > 0.02f * volume.voxel_size())
      ++disagreements;
  }
  ASSERT_GT(compared, 1000);
  EXPECT_EQ(disagreements, 0) << " of " << compared;
  // The voxels the other views alone saw are there, and min_weight 3 hides them from a view
  // where they hold the first surface.
  const RaycastResult from_second = raycast(volume, camera, views[1], options);
  EXPECT_LT(from_second.hits, raycast(volume, camera, views[1]).hits);
}

TEST(Raycast, RangeLimitsTheSearch) {
  const TsdfVolume volume = fused_corner();
  const PinholeCamera camera = test::small_camera();
  const Rigid3f pose = corner_views()[0];
  const RaycastResult full = raycast(volume, camera, pose);
  EXPECT_GT(full.hits, 60000);
  RaycastOptions near_only;
  near_only.depth_max = 0.5f;  // every surface is farther
  EXPECT_EQ(raycast(volume, camera, pose, near_only).hits, 0);
  RaycastOptions band;
  band.depth_min = 1.6f;
  band.depth_max = 2.0f;
  const RaycastResult limited = raycast(volume, camera, pose, band);
  EXPECT_GT(limited.hits, 0);
  EXPECT_LT(limited.hits, full.hits);
  for (std::size_t i = 0; i < limited.depth.size(); ++i) {
    const float d = limited.depth.data()[i];
    if (d > 0.0f) {
      ASSERT_TRUE(d >= 1.6f - 0.01f && d <= 2.0f + 0.02f) << d;
    }
  }
}

TEST(Raycast, InterpolatesAttributes) {
  const PinholeCamera camera = test::small_camera();
  ImageF reflectance(camera.width, camera.height, 3);
  for (std::size_t i = 0; i < reflectance.pixel_count(); ++i) {
    reflectance.data()[3 * i] = -2.0f;
    reflectance.data()[3 * i + 1] = -1.0f;
    reflectance.data()[3 * i + 2] = -0.5f;
  }
  ImageU8 strokes(camera.width, camera.height, 1, 9);
  const TsdfVolume volume = fused_corner({}, {&reflectance, &strokes});
  const RaycastResult cast = raycast(volume, camera, corner_views()[0]);
  ASSERT_FALSE(cast.log_reflectance.empty());
  std::int64_t with_reflectance = 0;
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      if (cast.depth(x, y) <= 0.0f) {
        EXPECT_EQ(cast.reflectance_weight(x, y), 0.0f);
        continue;
      }
      if (cast.reflectance_weight(x, y) <= 0.0f) continue;
      ++with_reflectance;
      EXPECT_NEAR(cast.log_reflectance(x, y, 0), -2.0f, 1e-5f);
      EXPECT_NEAR(cast.log_reflectance(x, y, 1), -1.0f, 1e-5f);
      EXPECT_NEAR(cast.log_reflectance(x, y, 2), -0.5f, 1e-5f);
      EXPECT_EQ(cast.stroke_id(x, y), 9);
    }
  EXPECT_GT(static_cast<double>(with_reflectance), 0.99 * static_cast<double>(cast.hits));
  RaycastOptions geometry_only;
  geometry_only.attributes = false;
  EXPECT_TRUE(raycast(volume, camera, corner_views()[0], geometry_only).log_reflectance.empty());
}

// Every image of two ray-casts, bit for bit.
void expect_same_images(const RaycastResult& a, const RaycastResult& b) {
  EXPECT_EQ(a.hits, b.hits);
  EXPECT_TRUE(test::bit_identical(a.depth, b.depth));
  EXPECT_TRUE(test::bit_identical(a.vertices, b.vertices));
  EXPECT_TRUE(test::bit_identical(a.normals, b.normals));
  EXPECT_TRUE(test::bit_identical(a.log_reflectance, b.log_reflectance));
  EXPECT_TRUE(test::bit_identical(a.reflectance_weight, b.reflectance_weight));
  EXPECT_TRUE(test::bit_identical(a.stroke_id, b.stroke_id));
}

// A ray-cast on the AVX2 path (where the CPU has it) and on the baseline path give the same images.
void expect_same_on_both_paths(const TsdfVolume& volume, const PinholeCamera& camera, const Rigid3f& pose,
                               const RaycastOptions& options, std::int64_t min_hits) {
  const RaycastResult avx2 = raycast(volume, camera, pose, options);
  const RaycastResult baseline = [&] {
    const intrinsic::detail::ScopedBaselineIsa scoped;
    return raycast(volume, camera, pose, options);
  }();
  ASSERT_GT(avx2.hits, min_hits);
  expect_same_images(avx2, baseline);
}

// The footprints, the splatting and the Newton steps run as vectors of 8 lanes with AVX2 and of 4
// on the baseline, each lane computing what the others do for its cell or pixel: both paths give
// the same images, bit for bit. Covered: both storages, attributes that change from pixel to
// pixel, min_weight above 1, views from outside and from inside the fused region, rows of any
// width, and grazing rays (the ball's rim) whose Newton steps fail and are bisected.
TEST(Raycast, Avx2AndBaselinePathsGiveTheSameBits) {
  if (!intrinsic::detail::use_avx2()) GTEST_SKIP() << "the AVX2 path is not taken on this machine";
  const AnalyticScene scene = corner_scene();
  const PinholeCamera camera = test::small_camera();
  ImageF reflectance(camera.width, camera.height, 3);
  ImageU8 strokes(camera.width, camera.height, 1);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      for (int c = 0; c < 3; ++c) reflectance(x, y, c) = -0.01f * static_cast<float>((x + 2 * y + c) % 37);
      strokes(x, y) = static_cast<std::uint8_t>((x / 16 + y / 16) % 3);
    }
  // Rows whose width is not a multiple of the vector width (their last pixels start one by one).
  PinholeCamera cropped = camera;
  cropped.width -= 3;
  const std::vector<Rigid3f> views = corner_views();
  const std::vector<Rigid3f> poses = {views[0], views[2], test::look_at({0.6f, -0.9f, 1.1f}, {-0.35f, 0.3f, 0.25f}),
                                      test::look_at({0.05f, -0.15f, 0.45f}, {-0.3f, 0.4f, 0.3f})};
  for (const TsdfPrecision precision : {TsdfPrecision::kInt16, TsdfPrecision::kFloat32}) {
    TsdfVolume volume(VolumeOptions{.tsdf_precision = precision});
    for (const Rigid3f& pose : {views[0], views[0], views[1], views[2]})
      volume.integrate(scene.render_depth(camera, pose), camera, pose, {&reflectance, &strokes});
    for (const int min_weight : {1, 2}) {
      RaycastOptions options;
      options.min_weight = min_weight;
      for (const Rigid3f& pose : poses)
        for (const PinholeCamera& view_camera : {camera, cropped})
          expect_same_on_both_paths(volume, view_camera, pose, options, 10000);
    }
  }
}

// The vector march cuts each weight byte out of the 32-bit word holding it; weights above 127
// and a min_weight above 127 check that the whole byte is taken. Voxels seen from the first view
// reach weight 150, the others stay below min_weight 140.
TEST(Raycast, Avx2AndBaselinePathsAgreeOnWeightsAbove127) {
  if (!intrinsic::detail::use_avx2()) GTEST_SKIP() << "the AVX2 path is not taken on this machine";
  const AnalyticScene scene = corner_scene();
  const PinholeCamera camera = test::small_camera();
  const std::vector<Rigid3f> views = corner_views();
  TsdfVolume volume(VolumeOptions{.max_weight = 255, .attributes = false});
  const ImageF first_depth = scene.render_depth(camera, views[0]);
  for (int k = 0; k < 150; ++k) volume.integrate(first_depth, camera, views[0]);
  for (int k = 0; k < 20; ++k) volume.integrate(scene.render_depth(camera, views[2]), camera, views[2]);
  RaycastOptions options;
  options.min_weight = 140;
  for (const Rigid3f& pose : {views[0], views[1]}) expect_same_on_both_paths(volume, camera, pose, options, 5000);
}

// Each thread starts its rays with empty caches, so the images must not depend on how rows are
// shared among threads.
TEST(Raycast, SameOutputForAnyThreadCount) {
  const TsdfVolume volume = fused_corner();
  const PinholeCamera camera = test::small_camera();
  const Rigid3f pose = corner_views()[1];
  auto run = [&](int threads) {
    const ScopedThreadCount scoped(threads);
    return raycast(volume, camera, pose);
  };
  const RaycastResult one = run(1);
  ASSERT_GT(one.hits, 10000);
  expect_same_images(one, run(2));
  expect_same_images(one, run(3));
}

// Every pixel of a reused result is written: a ray-cast into the buffers of another view's (with
// surfaces where this one has none) equals a ray-cast into fresh ones; and so does one into a
// copy of a result.
TEST(Raycast, ReusedBuffersHoldOnlyTheNewView) {
  const PinholeCamera camera = test::small_camera();
  ImageF reflectance(camera.width, camera.height, 3, -1.0f);
  ImageU8 strokes(camera.width, camera.height, 1, 4);
  const TsdfVolume volume = fused_corner({}, {&reflectance, &strokes});
  const Rigid3f close_up = test::look_at({0.05f, -0.15f, 0.45f}, {-0.3f, 0.4f, 0.3f});
  RaycastResult reused = raycast(volume, camera, corner_views()[0]);
  raycast(volume, camera, close_up, {}, reused);
  const RaycastResult fresh = raycast(volume, camera, close_up);
  ASSERT_GT(fresh.hits, 1000);
  expect_same_images(reused, fresh);
  // A copy of a result keeps its images, not its working memory: casting into both gives the same.
  RaycastResult copy = reused;
  raycast(volume, camera, corner_views()[1], {}, copy);
  raycast(volume, camera, corner_views()[1], {}, reused);
  expect_same_images(copy, reused);
  expect_same_images(copy, raycast(volume, camera, corner_views()[1]));
}

TEST(Raycast, EmptyVolumeHasNoSurface) {
  const TsdfVolume volume;
  const RaycastResult cast = raycast(volume, test::small_camera(), Rigid3f::Identity());
  EXPECT_EQ(cast.hits, 0);
  RaycastOptions bad;
  bad.min_weight = 0;
  EXPECT_THROW(raycast(volume, test::small_camera(), Rigid3f::Identity(), bad), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::volume
