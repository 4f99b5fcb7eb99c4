#include "intrinsic/synth/collection.hpp"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/synth/render.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

class Collection : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(facade_scene());
    views_ = new std::vector<CollectionView>(facade_views(6));
    TrackOptions options;
    options.points_per_view = 150;
    model_ = new io::ColmapModel(make_colmap_model(*scene_, camera_, *views_, options));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete views_;
    delete scene_;
  }

  static inline const PinholeCamera camera_ = facade_camera(160, 120);
  static inline Scene* scene_ = nullptr;
  static inline std::vector<CollectionView>* views_ = nullptr;
  static inline io::ColmapModel* model_ = nullptr;
};

TEST_F(Collection, ExactPinholeCameraAndPoses) {
  ASSERT_EQ(model_->cameras.size(), 1u);
  const io::ColmapCamera& c = model_->cameras.at(1);
  EXPECT_EQ(c.model, io::ColmapCameraModel::kPinhole);
  EXPECT_EQ(c.width, 160);
  EXPECT_EQ(c.height, 120);
  // COLMAP's principal point is half a pixel further: its top-left pixel centre is (0.5, 0.5).
  EXPECT_EQ(c.params, (std::vector<double>{camera_.fx, camera_.fy, camera_.cx + 0.5, camera_.cy + 0.5}));
  ASSERT_EQ(model_->images.size(), views_->size());
  for (std::size_t k = 0; k < views_->size(); ++k) {
    const io::ColmapImage& image = model_->images.at(static_cast<std::uint32_t>(k + 1));
    EXPECT_EQ(image.name, (*views_)[k].name + ".png");
    EXPECT_TRUE(image.world_from_camera().isApprox((*views_)[k].world_from_camera, 1e-12));
  }
}

TEST_F(Collection, EveryObservationIsTheExactProjectionOfAVisiblePoint) {
  ASSERT_GT(model_->points.size(), 300u);
  std::size_t observations = 0;
  for (const auto& [id, point] : model_->points) {
    ASSERT_GE(point.track.size(), 2u);
    std::set<std::uint32_t> images;
    for (const io::ColmapTrackElement& element : point.track) {
      EXPECT_TRUE(images.insert(element.image_id).second) << "an image twice in one track";
      const io::ColmapImage& image = model_->images.at(element.image_id);
      ASSERT_LT(element.point2d_index, image.points2d.size());
      const io::ColmapPoint2D& observed = image.points2d[element.point2d_index];
      EXPECT_EQ(observed.point3d_id, static_cast<std::int64_t>(id));
      // Re-projection with the pose and COLMAP's pinhole: within 1e-3 px.
      const Vector3d in_camera = image.camera_from_world * point.xyz;
      const std::vector<double>& p = model_->cameras.at(1).params;
      const Vector2d projected(p[0] * in_camera.x() / in_camera.z() + p[2], p[1] * in_camera.y() / in_camera.z() + p[3]);
      EXPECT_LT((projected - observed.xy).norm(), 1e-3);
      // The ray through that pixel (library convention) meets the point itself, first.
      const Vector2d pixel = observed.xy - Vector2d::Constant(io::kColmapPixelOffset);
      const auto hit = scene_->trace(camera_ray(camera_, image.world_from_camera(), pixel));
      ASSERT_TRUE(hit);
      EXPECT_LT((hit->point.cast<double>() - point.xyz).norm(), 2e-3);
      ++observations;
    }
  }
  EXPECT_GT(static_cast<double>(observations) / static_cast<double>(model_->points.size()), 2.5);
}

TEST_F(Collection, TracksListEveryViewThatSeesThePoint) {
  int checked = 0;
  for (const auto& [id, point] : model_->points) {
    if (++checked > 200) break;
    std::set<std::uint32_t> in_track;
    for (const auto& element : point.track) in_track.insert(element.image_id);
    for (std::size_t k = 0; k < views_->size(); ++k) {
      if (in_track.count(static_cast<std::uint32_t>(k + 1))) continue;
      // Not in the track: outside the image, or the ray toward it stops at a nearer surface
      // (or meets it too obliquely).
      const Rigid3d& pose = (*views_)[k].world_from_camera;
      const Vector3d in_camera = pose.inverse() * point.xyz;
      if (in_camera.z() <= 0.0) continue;
      const Eigen::Vector2f pixel = camera_.project(in_camera.cast<float>());
      if (!camera_.contains(pixel)) continue;
      const Vector3d offset = point.xyz - pose.translation();
      const auto hit = scene_->trace(Ray{pose.translation().cast<float>(), offset.normalized().cast<float>()});
      ASSERT_TRUE(hit);
      const bool hidden = hit->t < offset.norm() - 1e-3;
      const bool grazing = std::abs(hit->normal.cast<double>().dot(offset.normalized())) < 0.1;
      EXPECT_TRUE(hidden || grazing) << "point " << id << " visible in image " << k + 1 << " but not in its track";
    }
  }
}

TEST_F(Collection, PointsLieOnManySurfaces) {
  std::set<int> objects;
  for (const auto& [id, point] : model_->points) {
    const Vector3d origin = point.xyz + Vector3d(0, -0.01, 0.01);
    // Which object the point is on: the one a short ray back onto it meets.
    const auto hit = scene_->trace(Ray{origin.cast<float>(), (point.xyz - origin).normalized().cast<float>()});
    if (hit) objects.insert(hit->object);
  }
  EXPECT_GT(objects.size(), 15u);
}

TEST(TrackOptions, ValidateNamesTheField) {
  TrackOptions options;
  options.min_track_length = 0;
  try {
    options.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("min_track_length"), std::string::npos);
  }
}

}  // namespace
}  // namespace intrinsic::synth
