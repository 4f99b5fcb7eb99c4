#include "intrinsic/volume/tsdf_volume.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"
#include "support/analytic_scene.hpp"

namespace intrinsic::volume {
namespace {

using test::AnalyticScene;

struct View {
  PinholeCamera camera = test::small_camera();
  Rigid3f pose;
};

// Checks a single-view integration of `scene` against its analytic geometry: the stored TSDF of
// every observed voxel equals the truncated projective distance within half a voxel, and the
// zero crossings between neighbouring voxels lie within half a voxel of the surface. Only
// voxels whose viewing ray meets the surface at less than `max_angle_deg` from its normal are
// compared (at grazing angles a pixel spans more depth than a voxel).
void expect_matches_scene(const TsdfVolume& volume, const AnalyticScene& scene, const Rigid3f& pose,
                          float max_angle_deg = 60.0f) {
  const float voxel = volume.voxel_size(), truncation = volume.options().truncation;
  const float min_cosine = std::cos(max_angle_deg * 3.14159265f / 180.0f);
  auto frontal = [&](const Eigen::Vector3f& point) {
    const Eigen::Vector3f direction = (point - pose.translation()).normalized();
    const auto hit = scene.intersect(pose.translation(), direction);
    return hit && hit->normal.dot(-direction) >= min_cosine;
  };
  std::int64_t compared = 0, crossings = 0;
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i) {
    if (volume.weight(i) == 0) continue;
    const Eigen::Vector3i v = volume.voxel_coordinates(i);
    const Eigen::Vector3f centre = volume.voxel_center(v);
    if (!frontal(centre)) continue;
    const auto distance = scene.projective_distance(pose, centre);
    ASSERT_TRUE(distance.has_value());
    ASSERT_GE(*distance, -truncation - 0.5f * voxel) << "voxel behind the band was updated";
    EXPECT_NEAR(volume.tsdf(i) * truncation, std::min(*distance, truncation), 0.5f * voxel)
        << "voxel " << v.transpose();
    ++compared;
    for (int axis = 0; axis < 3; ++axis) {
      const std::int64_t j = volume.find_voxel(v + Eigen::Vector3i::Unit(axis));
      if (j < 0 || volume.weight(j) == 0) continue;
      const float a = volume.tsdf(i), b = volume.tsdf(j);
      if ((a < 0.0f) == (b < 0.0f)) continue;
      const Eigen::Vector3f crossing = centre + a / (a - b) * voxel * Eigen::Vector3f::Unit(axis);
      EXPECT_LE(scene.distance(crossing), 0.5f * voxel) << "crossing near voxel " << v.transpose();
      ++crossings;
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_GT(crossings, 200);
}

AnalyticScene tilted_plane() {
  AnalyticScene scene;
  scene.add_plane({0.2f, 0.1f, 1.0f}, 0.0f);
  return scene;
}

View plane_view() { return {test::small_camera(), test::look_at({0.3f, -0.5f, 1.2f}, {0.0f, 0.0f, 0.0f})}; }

TEST(VolumeOptions, ValidateNamesTheField) {
  VolumeOptions options;
  options.truncation = 0.01f;
  try {
    options.validate();
    FAIL() << "accepted a truncation below 2 voxels";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("truncation"), std::string::npos);
  }
  options = {};
  options.max_weight = 300;
  EXPECT_THROW(options.validate(), InvalidArgument);
  EXPECT_THROW(TsdfVolume(VolumeOptions{.voxel_size = -1.0f}), InvalidArgument);
}

TEST(VolumeOptions, BytesPerVoxel) {
  VolumeOptions options;
  EXPECT_EQ(options.bytes_per_voxel(), 2u + 1u + 12u + 1u + 1u);
  options.attributes = false;
  EXPECT_EQ(options.bytes_per_voxel(), 3u);
  options.tsdf_precision = TsdfPrecision::kFloat32;
  EXPECT_EQ(options.bytes_per_voxel(), 5u);
}

TEST(TsdfVolume, PlaneMatchesItsAnalyticTsdf) {
  const AnalyticScene scene = tilted_plane();
  const View view = plane_view();
  TsdfVolume volume;
  const IntegrationSummary summary = volume.integrate(scene.render_depth(view.camera, view.pose), view.camera, view.pose);
  EXPECT_GT(summary.new_blocks, 0);
  EXPECT_EQ(summary.touched_blocks, volume.block_count());
  EXPECT_FALSE(summary.capacity_reached);
  expect_matches_scene(volume, scene, view.pose);
}

TEST(TsdfVolume, FineVoxelsWork) {
  // 4 mm voxels want the full sensor resolution: a pixel of the half-size camera spans 5 mm.
  const AnalyticScene scene = tilted_plane();
  const View view{test::vga_camera(), plane_view().pose};
  TsdfVolume volume(VolumeOptions{.voxel_size = 0.004f, .truncation = 0.016f});
  volume.integrate(scene.render_depth(view.camera, view.pose), view.camera, view.pose);
  expect_matches_scene(volume, scene, view.pose);
}

TEST(TsdfVolume, SphereMatchesItsAnalyticTsdf) {
  AnalyticScene scene;
  scene.add_sphere({0.1f, 0.2f, 0.3f}, 0.3f);
  const Rigid3f pose = test::look_at({0.9f, 0.6f, 0.8f}, {0.1f, 0.2f, 0.3f});
  const PinholeCamera camera = test::small_camera();
  TsdfVolume volume;
  volume.integrate(scene.render_depth(camera, pose), camera, pose);
  expect_matches_scene(volume, scene, pose);
}

TEST(TsdfVolume, AllocatesOnlyBlocksNearTheSurface) {
  const AnalyticScene scene = tilted_plane();
  const View view = plane_view();
  TsdfVolume volume;
  volume.integrate(scene.render_depth(view.camera, view.pose), view.camera, view.pose);
  // A block lies within the band if some point of it is within the truncation of the plane.
  const float block = kBlockSide * volume.voxel_size();
  const float half_diagonal = 0.5f * std::sqrt(3.0f) * block;
  for (std::int64_t b = 0; b < volume.block_count(); ++b) {
    const Eigen::Vector3f centre = (volume.block_coordinates(b).cast<float>().array() + 0.5f) * block;
    EXPECT_LE(scene.distance(centre), volume.options().truncation + half_diagonal);
  }
}

// Whether the segment a -> b meets the box [low - margin, low + size + margin]^3 (slab method).
bool segment_meets_box(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& low, float size,
                       float margin) {
  float enter = 0.0f, leave = 1.0f;
  for (int i = 0; i < 3; ++i) {
    const float lo = low[i] - margin, hi = low[i] + size + margin, d = b[i] - a[i];
    if (d == 0.0f) {
      if (a[i] < lo || a[i] > hi) return false;
      continue;
    }
    const float t0 = (lo - a[i]) / d, t1 = (hi - a[i]) / d;
    enter = std::max(enter, std::min(t0, t1));
    leave = std::min(leave, std::max(t0, t1));
  }
  return enter <= leave;
}

TEST(TsdfVolume, AllocatesTheBlocksThatTheBandsPass) {
  // A sphere in front of a tilted plane: bands at every angle, and depth edges between them.
  AnalyticScene scene = tilted_plane();
  scene.add_sphere({0.05f, -0.1f, 0.15f}, 0.12f);
  const View view = plane_view();
  const ImageF depth = scene.render_depth(view.camera, view.pose);
  TsdfVolume volume;
  volume.integrate(depth, view.camera, view.pose);
  const VolumeOptions& options = volume.options();
  const float block = kBlockSide * options.voxel_size;
  // Reference: per pixel, the blocks that the band segment [d - truncation, d + truncation] on
  // its ray meets. A block the segment meets with a margin of 1e-4 block must be allocated; an
  // allocated block must be met by some segment within that margin.
  std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> segments;  // in block units
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x) {
      const float d = depth(x, y);
      if (!(d >= options.depth_min && d <= options.depth_max)) continue;
      const Eigen::Vector3f ray = view.pose.linear() * view.camera.ray(static_cast<float>(x), static_cast<float>(y));
      segments.emplace_back((view.pose.translation() + (d - options.truncation) * ray) / block,
                            (view.pose.translation() + (d + options.truncation) * ray) / block);
    }
  ASSERT_GT(segments.size(), 1000u);
  constexpr float kMargin = 1e-4f;
  std::int64_t required = 0;
  for (const auto& [a, b] : segments) {
    const Eigen::Vector3i low = a.cwiseMin(b).array().floor().cast<int>(), high = a.cwiseMax(b).array().floor().cast<int>();
    for (int z = low.z(); z <= high.z(); ++z)
      for (int y = low.y(); y <= high.y(); ++y)
        for (int x = low.x(); x <= high.x(); ++x)
          if (segment_meets_box(a, b, Eigen::Vector3f(x, y, z), 1.0f, -kMargin)) {
            ++required;
            ASSERT_GE(volume.find_block({x, y, z}), 0) << "block " << x << " " << y << " " << z << " not allocated";
          }
  }
  EXPECT_GT(required, static_cast<std::int64_t>(segments.size()));
  for (std::int64_t k = 0; k < volume.block_count(); ++k) {
    const Eigen::Vector3f low = volume.block_coordinates(k).cast<float>();
    bool met = false;
    for (const auto& [a, b] : segments)
      if ((met = segment_meets_box(a, b, low, 1.0f, kMargin))) break;
    EXPECT_TRUE(met) << "block " << volume.block_coordinates(k).transpose() << " allocated but no band meets it";
  }
}

TEST(TsdfVolume, AveragesObservationsAndCapsTheWeight) {
  AnalyticScene near_scene, far_scene;
  near_scene.add_plane({0.0f, 0.0f, 1.0f}, 0.01f);   // the plane z = 0 seen from above, 1 cm higher
  far_scene.add_plane({0.0f, 0.0f, 1.0f}, -0.01f);   // and 1 cm lower
  const PinholeCamera camera = test::small_camera();
  const Rigid3f pose = test::look_at({0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, 0.0f}, Eigen::Vector3f::UnitY());
  TsdfVolume volume(VolumeOptions{.max_weight = 4});
  const ImageF near_depth = near_scene.render_depth(camera, pose), far_depth = far_scene.render_depth(camera, pose);
  volume.integrate(near_depth, camera, pose);
  volume.integrate(far_depth, camera, pose);
  // The voxel row straight below the camera: the average of both observations is the plane z=0.
  for (int z = -3; z <= 2; ++z) {
    const std::int64_t i = volume.find_voxel({0, 0, z});
    ASSERT_GE(i, 0);
    const float height = volume.voxel_center({0, 0, z}).z();
    EXPECT_EQ(volume.weight(i), 2);
    EXPECT_NEAR(volume.tsdf(i) * volume.options().truncation, height, 1e-4f) << "z " << z;
  }
  for (int k = 0; k < 6; ++k) volume.integrate(near_depth, camera, pose);
  EXPECT_EQ(volume.weight(volume.find_voxel({0, 0, 0})), 4);
}

TEST(TsdfVolume, CapacityOverflowIsReported) {
  const AnalyticScene scene = tilted_plane();
  const View view = plane_view();
  const ImageF depth = scene.render_depth(view.camera, view.pose);
  TsdfVolume volume(VolumeOptions{.max_blocks = 12});
  const IntegrationSummary first = volume.integrate(depth, view.camera, view.pose);
  EXPECT_TRUE(first.capacity_reached);
  EXPECT_GT(first.dropped_blocks, 0);
  EXPECT_EQ(first.new_blocks, 12);
  EXPECT_EQ(volume.block_count(), 12);
  EXPECT_TRUE(volume.capacity_reached());
  EXPECT_NE(first.brief().find("capacity reached"), std::string::npos);
  const IntegrationSummary second = volume.integrate(depth, view.camera, view.pose);
  EXPECT_TRUE(second.capacity_reached);
  EXPECT_EQ(second.new_blocks, 0);
  EXPECT_EQ(second.dropped_blocks, first.dropped_blocks);
  EXPECT_EQ(volume.allocate_block({100, 100, 100}), -1);
  // The blocks that were allocated hold correct values.
  expect_matches_scene(volume, scene, view.pose);
}

TEST(TsdfVolume, ByteCapacityBoundsTheStorage) {
  const AnalyticScene scene = tilted_plane();
  const View view = plane_view();
  const ImageF depth = scene.render_depth(view.camera, view.pose);
  TsdfVolume unbounded;
  unbounded.integrate(depth, view.camera, view.pose);
  const std::int64_t needed = unbounded.block_count();
  ASSERT_GT(needed, 40);

  VolumeOptions options;
  // Attributes on: 512 voxels x 17 bytes + 16 bytes of coordinates and stamp + 4 hash slots of 16.
  EXPECT_EQ(options.bytes_per_block(), 512u * 17u + 16u + 64u);
  // Room for half the blocks and most of one more.
  const std::int64_t half = needed / 2;
  options.max_bytes = static_cast<std::size_t>(half + 1) * options.bytes_per_block() - 1;
  EXPECT_EQ(options.block_capacity(), half);
  TsdfVolume volume(options);
  const IntegrationSummary summary = volume.integrate(depth, view.camera, view.pose);
  EXPECT_TRUE(summary.capacity_reached);
  EXPECT_EQ(summary.dropped_blocks, needed - half);
  EXPECT_EQ(volume.block_count(), half);
  EXPECT_LE(volume.memory_bytes(), options.max_bytes);
  expect_matches_scene(volume, scene, view.pose);

  // The smaller bound applies.
  options.max_blocks = 5;
  EXPECT_EQ(options.block_capacity(), 5);
  options.max_bytes = 3 * options.bytes_per_block();
  try {
    options.validate();
    FAIL() << "accepted a byte capacity below 4 blocks";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_bytes"), std::string::npos);
  }
}

TEST(TsdfVolume, FusesAttributesNearTheSurface) {
  const AnalyticScene scene = tilted_plane();
  const View view = plane_view();
  const ImageF depth = scene.render_depth(view.camera, view.pose);
  ImageF reflectance(depth.width(), depth.height(), 3);
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x) {
      reflectance(x, y, 0) = -1.0f;
      reflectance(x, y, 1) = -0.5f;
      reflectance(x, y, 2) = -0.25f;
    }
  ImageU8 strokes(depth.width(), depth.height(), 1);
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width() / 2; ++x) strokes(x, y) = 3;
  TsdfVolume volume;
  volume.integrate(depth, view.camera, view.pose, {&reflectance, &strokes});
  const float band = volume.options().attribute_band_voxels * volume.voxel_size();
  const Rigid3f camera_from_world = view.pose.inverse();
  std::int64_t fused = 0;
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i) {
    if (volume.weight(i) == 0) continue;
    const Eigen::Vector3f centre = volume.voxel_center(volume.voxel_coordinates(i));
    const float distance = *scene.projective_distance(view.pose, centre);
    const ConstVoxelArrays arrays = std::as_const(volume).arrays();
    if (std::abs(distance) > band + 0.5f * volume.voxel_size()) {
      EXPECT_EQ(arrays.reflectance_weight[i], 0);
      EXPECT_EQ(arrays.stroke_id[i], 0);
      continue;
    }
    if (std::abs(distance) > band - 0.5f * volume.voxel_size()) continue;  // nearest-pixel margin
    ++fused;
    EXPECT_EQ(arrays.reflectance_weight[i], 1);
    EXPECT_EQ(Eigen::Map<const Eigen::Vector3f>(arrays.log_reflectance + 3 * i), Eigen::Vector3f(-1.0f, -0.5f, -0.25f));
    const float u = view.camera.project(camera_from_world * centre).x();
    if (std::abs(u - 159.5f) > 2.0f) {
      EXPECT_EQ(arrays.stroke_id[i], u < 159.5f ? 3 : 0);
    }
  }
  EXPECT_GT(fused, 1000);
}

TEST(TsdfVolume, AttributesNeedTheChannels) {
  const View view = plane_view();
  const ImageF depth = tilted_plane().render_depth(view.camera, view.pose);
  const ImageU8 strokes(depth.width(), depth.height(), 1);
  TsdfVolume volume(VolumeOptions{.attributes = false});
  EXPECT_THROW(volume.integrate(depth, view.camera, view.pose, {nullptr, &strokes}), InvalidArgument);
  EXPECT_THROW(volume.integrate(ImageF(10, 10, 1), view.camera, view.pose), InvalidArgument);
}

TEST(TsdfVolume, SameOutputForAnyThreadCount) {
  const View view = plane_view();
  const ImageF depth = tilted_plane().render_depth(view.camera, view.pose);
  auto run = [&](int threads) {
    ScopedThreadCount scoped(threads);
    TsdfVolume volume(VolumeOptions{.attributes = false});
    volume.integrate(depth, view.camera, view.pose);
    volume.integrate(depth, view.camera, test::look_at({0.5f, -0.3f, 1.0f}, {0.0f, 0.0f, 0.0f}));
    return volume;
  };
  const TsdfVolume one = run(1), two = run(2);
  ASSERT_EQ(one.block_count(), two.block_count());
  for (std::int64_t b = 0; b < one.block_count(); ++b) ASSERT_EQ(one.block_coordinates(b), two.block_coordinates(b));
  for (std::int64_t i = 0; i < one.voxel_count(); ++i) {
    ASSERT_EQ(one.arrays().tsdf_i16[i], two.arrays().tsdf_i16[i]);
    ASSERT_EQ(one.weight(i), two.weight(i));
  }
}

// The update and the band walk compute every voxel and pixel in the same order on both paths:
// the AVX2 and the baseline integration give the same volume, bit for bit. The frames have
// invalid pixels and a depth edge, so that every branch of the update (nearest depth, blended
// depth, skipped voxels) is taken.
TEST(TsdfVolume, Avx2AndBaselinePathsGiveTheSameBits) {
  if (!intrinsic::detail::use_avx2()) GTEST_SKIP() << "the AVX2 path is not taken on this machine";
  AnalyticScene scene = tilted_plane();
  scene.add_sphere({0.05f, 0.0f, 0.15f}, 0.12f);
  const std::array<View, 2> views = {plane_view(),
                                     View{test::small_camera(), test::look_at({0.5f, -0.3f, 1.0f}, {0.0f, 0.0f, 0.0f})}};
  // Each view's depth with a hole of no samples, and attributes that change from pixel to pixel.
  auto frame = [&](const View& view, int round) {
    ImageF depth = scene.render_depth(view.camera, view.pose);
    for (int y = 10; y < 30; ++y)
      for (int x = 40; x < 70; ++x) depth(x, y) = 0.0f;
    ImageF reflectance(depth.width(), depth.height(), 3);
    ImageU8 strokes(depth.width(), depth.height(), 1);
    for (int y = 0; y < depth.height(); ++y)
      for (int x = 0; x < depth.width(); ++x) {
        for (int c = 0; c < 3; ++c) reflectance(x, y, c) = -0.01f * static_cast<float>((x + 2 * y + c + round) % 37);
        strokes(x, y) = static_cast<std::uint8_t>((x / 16 + y / 16) % 3);
      }
    return std::tuple{std::move(depth), std::move(reflectance), std::move(strokes)};
  };
  auto run = [&](TsdfPrecision precision) {
    TsdfVolume volume(VolumeOptions{.tsdf_precision = precision});
    for (int round = 0; round < 3; ++round)  // weights up to 6, so that the averages round
      for (const View& view : views) {
        const auto [depth, reflectance, strokes] = frame(view, round);
        volume.integrate(depth, view.camera, view.pose, {&reflectance, &strokes});
      }
    return volume;
  };
  for (const TsdfPrecision precision : {TsdfPrecision::kInt16, TsdfPrecision::kFloat32}) {
    const TsdfVolume avx2 = run(precision);
    const TsdfVolume baseline = [&] {
      const intrinsic::detail::ScopedBaselineIsa scoped;
      return run(precision);
    }();
    ASSERT_EQ(avx2.block_count(), baseline.block_count());
    const ConstVoxelArrays a = avx2.arrays(), b = baseline.arrays();
    const auto n = static_cast<std::size_t>(avx2.voxel_count());
    auto same = [n](const auto* x, const auto* y, std::size_t values) {
      return (x == nullptr && y == nullptr) || std::memcmp(x, y, n * values * sizeof(*x)) == 0;
    };
    EXPECT_TRUE(same(a.tsdf_i16, b.tsdf_i16, 1));
    EXPECT_TRUE(same(a.tsdf_f32, b.tsdf_f32, 1));
    EXPECT_TRUE(same(a.weight, b.weight, 1));
    EXPECT_TRUE(same(a.log_reflectance, b.log_reflectance, 3));
    EXPECT_TRUE(same(a.reflectance_weight, b.reflectance_weight, 1));
    EXPECT_TRUE(same(a.stroke_id, b.stroke_id, 1));
  }
}

TEST(TsdfVolume, CompactStorageIsWithinOneRoundingOfFloat) {
  const View view = plane_view();
  const ImageF depth = tilted_plane().render_depth(view.camera, view.pose);
  TsdfVolume compact, exact(VolumeOptions{.tsdf_precision = TsdfPrecision::kFloat32});
  compact.integrate(depth, view.camera, view.pose);
  exact.integrate(depth, view.camera, view.pose);
  ASSERT_EQ(compact.voxel_count(), exact.voxel_count());
  EXPECT_EQ(exact.arrays().tsdf_i16, nullptr);
  for (std::int64_t i = 0; i < compact.voxel_count(); ++i)
    ASSERT_NEAR(compact.tsdf(i), exact.tsdf(i), 0.5f / kTsdfScale + 1e-7f);
}

TEST(TsdfVolume, VoxelLookupAndNeighbourhood) {
  TsdfVolume volume;
  ASSERT_EQ(volume.allocate_block({-1, 0, 2}), 0);
  ASSERT_EQ(volume.allocate_block({0, 0, 2}), 1);
  EXPECT_EQ(volume.allocate_block({-1, 0, 2}), 0);
  EXPECT_EQ(volume.block_count(), 2);
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i) {
    const Eigen::Vector3i v = volume.voxel_coordinates(i);
    ASSERT_EQ(volume.find_voxel(v), i);
    ASSERT_EQ(volume.voxel_containing(volume.voxel_center(v)), v);
    EXPECT_EQ(volume.weight(i), 0);
    EXPECT_EQ(volume.tsdf(i), 1.0f);
  }
  EXPECT_EQ(volume.find_voxel({-9, 0, 16}), -1);  // block (-2, 0, 2)
  EXPECT_EQ(volume.find_voxel({0, 0, 15}), -1);   // block (0, 0, 1)
  // Around voxel (-1, 0, 16), on the boundary between the two blocks and the unallocated ones.
  const Eigen::Vector3i centre(-1, 0, 16);
  const auto around = volume.neighbourhood(centre);
  for (int dz = -1, k = 0; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx, ++k) {
        const Eigen::Vector3i n = centre + Eigen::Vector3i(dx, dy, dz);
        const bool allocated = n.x() >= -8 && n.x() < 8 && n.y() >= 0 && n.y() < 8 && n.z() >= 16 && n.z() < 24;
        EXPECT_EQ(around[static_cast<std::size_t>(k)] >= 0, allocated) << n.transpose();
        if (allocated) {
          EXPECT_EQ(volume.voxel_coordinates(around[static_cast<std::size_t>(k)]), n);
        }
      }
}

TEST(TsdfVolume, TrilinearSampleOfALinearField) {
  TsdfVolume volume(VolumeOptions{.tsdf_precision = TsdfPrecision::kFloat32});
  volume.allocate_block({0, 0, 0});
  volume.allocate_block({1, 0, 0});
  const Eigen::Vector3f slope(0.02f, -0.03f, 0.05f);  // per voxel
  auto field = [&](const Eigen::Vector3f& q) { return slope.dot(q) - 0.2f; };  // q in voxel units
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i) {
    const Eigen::Vector3f q = volume.voxel_coordinates(i).cast<float>().array() + 0.5f;
    volume.set_tsdf(i, field(q), 1);
  }
  const float voxel = volume.voxel_size();
  for (const Eigen::Vector3f& q : {Eigen::Vector3f(3.2f, 4.7f, 2.5f), Eigen::Vector3f(7.9f, 1.1f, 6.3f),
                                  Eigen::Vector3f(8.0f, 0.5f, 0.5f)}) {
    const auto sample = volume.sample(q * voxel);
    ASSERT_TRUE(sample.has_value()) << q.transpose();
    EXPECT_NEAR(sample->tsdf, field(q), 1e-5f);
    EXPECT_LT((sample->gradient - slope / voxel).norm(), 1e-3f);
  }
  EXPECT_FALSE(volume.sample(Eigen::Vector3f(0.3f, 4.0f, 4.0f) * voxel).has_value());   // corner in block -1
  EXPECT_FALSE(volume.sample(Eigen::Vector3f(15.7f, 4.0f, 4.0f) * voxel).has_value());  // corner in block 2
  volume.set_tsdf(volume.find_voxel({4, 4, 4}), 0.0f, 0);
  EXPECT_FALSE(volume.sample(Eigen::Vector3f(4.2f, 4.2f, 4.2f) * voxel).has_value());  // unobserved corner
}

}  // namespace
}  // namespace intrinsic::volume
