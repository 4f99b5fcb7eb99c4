#include "intrinsic/synth/writers.hpp"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "intrinsic/core/color.hpp"
#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/synth/render.hpp"
#include "support/test_support.hpp"

namespace intrinsic::synth {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr int kWidth = 160, kHeight = 120;
// A half float keeps 11 significant bits down to 6.1e-5, then steps of 6e-8 (subnormals).
float half_tolerance(float value) { return value / 2048.0f + 6e-8f; }

class RgbdWriter : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    poses_ = new std::vector<Rigid3d>(room_trajectory(11));
    RgbdWriterOptions options;
    options.depth_noise = true;
    summary_ = write_rgbd_sequence(dir_->path() / "room", room_scene(), room_lighting(), camera_, *poses_, options);
  }
  static void TearDownTestSuite() {
    delete poses_;
    delete dir_;
  }
  static fs::path folder() { return dir_->path() / "room"; }

  static inline const PinholeCamera camera_ = room_camera(kWidth, kHeight);
  static inline test::TempDir* dir_ = nullptr;
  static inline std::vector<Rigid3d>* poses_ = nullptr;
  static inline WriteSummary summary_;
};

TEST_F(RgbdWriter, TumLayoutReadsBack) {
  EXPECT_EQ(summary_.frames, 11);
  for (const char* name : {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt", "camera.json", "scene_info.json"})
    EXPECT_TRUE(fs::is_regular_file(folder() / name)) << name;
  const io::RgbdSequence sequence = io::RgbdSequence::open(folder());
  EXPECT_EQ(sequence.layout(), io::RgbdLayout::kTum);
  ASSERT_EQ(sequence.size(), 11u);
  EXPECT_EQ(sequence.depth_scale(), 5000.0);
  EXPECT_EQ(sequence.camera().width, kWidth);
  EXPECT_EQ(sequence.camera().fx, camera_.fx);
  EXPECT_EQ(sequence.camera().cx, camera_.cx);
  ASSERT_TRUE(sequence.has_ground_truth());
  for (std::size_t k = 0; k < sequence.size(); ++k) {
    const io::RgbdFrameInfo& info = sequence.frames()[k];
    EXPECT_EQ(info.name, timestamp_name(1700000000.0 + static_cast<double>(k) / 30.0));
    EXPECT_TRUE(info.world_from_camera->isApprox((*poses_)[k], 1e-9));
    EXPECT_TRUE(fs::is_regular_file(folder() / "depth_noisy" / (info.name + ".png")));
  }
}

TEST_F(RgbdWriter, FilesHoldTheRenderedGroundTruth) {
  const io::RgbdSequence sequence = io::RgbdSequence::open(folder());
  const std::size_t k = 4;
  const RenderedFrame frame = render(room_scene(), room_lighting(), camera_, (*poses_)[k]);
  const io::RgbdFrame loaded = sequence.load(k);
  const std::string& name = sequence.frames()[k].name;
  const ImageF albedo = io::read_image(folder() / "albedo" / (name + ".exr"));
  const ImageF shading = io::read_image(folder() / "shading" / (name + ".exr"));
  int unclipped = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      // Depth: round(z * 5000) / 5000.
      EXPECT_LE(std::abs(loaded.depth(x, y) - frame.depth(x, y)), 0.5f / 5000.0f + 1e-6f);
      bool clipped = false;
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(albedo(x, y, c), frame.albedo(x, y, c), half_tolerance(frame.albedo(x, y, c)));
        EXPECT_NEAR(shading(x, y, c), frame.shading(x, y, c), half_tolerance(frame.shading(x, y, c)));
        clipped |= frame.image(x, y, c) >= 1.0f;
      }
      if (clipped) continue;
      ++unclipped;
      // The 8-bit colour is the sRGB encoding of albedo x shading, to half a level.
      for (int c = 0; c < 3; ++c) {
        const float encoded = linear_to_srgb(albedo(x, y, c) * shading(x, y, c));
        EXPECT_NEAR(linear_to_srgb(loaded.color(x, y, c)), encoded, 0.5f / 255.0f + 2e-3f * encoded) << x << "," << y;
      }
    }
  }
  EXPECT_GT(unclipped, kWidth * kHeight * 9 / 10);
}

// The re-projection check on the written files: frame i's 16-bit depth (exact to 1e-4 m) and the
// poses read back from groundtruth.txt, against frame j's per-ray query at the exact sub-pixel
// position (nearest-pixel look-ups in the 16-bit file would add the surface slope times half a
// pixel, centimetres at grazing angles).
TEST_F(RgbdWriter, WrittenDepthReprojectsWithTheWrittenPoses) {
  const io::RgbdSequence sequence = io::RgbdSequence::open(folder());
  const Scene scene = room_scene();
  const Shader shader(scene, room_lighting());
  const std::size_t i = 0, j = 10;
  const ImageF depth = sequence.load(i).depth;
  const Rigid3d& world_from_j = *sequence.frames()[j].world_from_camera;
  const Rigid3d j_from_i = world_from_j.inverse() * *sequence.frames()[i].world_from_camera;
  int in_view = 0, matched = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const Vector3d in_j = j_from_i * camera_.unproject(static_cast<float>(x), static_cast<float>(y), depth(x, y)).cast<double>();
      const Vector2d pixel(camera_.fx * in_j.x() / in_j.z() + camera_.cx, camera_.fy * in_j.y() / in_j.z() + camera_.cy);
      if (!camera_.contains(pixel.cast<float>())) continue;
      ++in_view;
      const SurfaceSample seen = sample_pixel(shader, camera_, world_from_j, pixel);
      if (std::abs(seen.depth - in_j.z()) <= 1e-3) {
        ++matched;
      } else {
        EXPECT_LT(seen.depth, in_j.z());  // hidden behind a nearer surface, never farther
      }
    }
  }
  EXPECT_GT(matched, 0.9 * in_view);
}

TEST_F(RgbdWriter, SceneInfoNamesTheChartPatches) {
  std::ifstream in(folder() / "scene_info.json");
  const nlohmann::json info = nlohmann::json::parse(in);
  ASSERT_EQ(info["color_charts"].size(), 1u);
  const auto& patches = info["color_charts"][0]["patches"];
  ASSERT_EQ(patches.size(), 24u);
  // The centre of patch 1, seen from a camera, has the patch's albedo.
  const Scene scene = room_scene();
  const auto& centre = patches[0]["centre_world"];
  const Vector3d point(centre[0], centre[1], centre[2]);
  const Vector3d eye = point + Vector3d(0, -1.0, 0.2);
  const auto hit = scene.trace(Ray{eye.cast<float>(), (point - eye).normalized().cast<float>()});
  ASSERT_TRUE(hit);
  EXPECT_EQ(scene.objects()[static_cast<std::size_t>(hit->object)].name, "color_chart");
  const Eigen::Vector3f albedo = scene.albedo(*hit);
  EXPECT_NEAR(albedo.x(), patches[0]["albedo_linear"][0].get<float>(), 1e-6f);
  EXPECT_NEAR(albedo.x(), 0.171441f, 1e-5f);  // "dark skin"
  EXPECT_EQ(info["timestamps"].size(), 11u);
  EXPECT_TRUE(info.contains("kinect_noise_model"));
}

class CollectionWriter : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    views_ = new std::vector<CollectionView>(facade_views(4, 3));
    CollectionWriterOptions options;
    options.tracks.points_per_view = 120;
    summary_ = write_photo_collection(dir_->path() / "facade", facade_scene({3}), camera_, *views_, options);
  }
  static void TearDownTestSuite() {
    delete views_;
    delete dir_;
  }
  static fs::path folder() { return dir_->path() / "facade"; }

  static inline const PinholeCamera camera_ = facade_camera(kWidth, kHeight);
  static inline test::TempDir* dir_ = nullptr;
  static inline std::vector<CollectionView>* views_ = nullptr;
  static inline WriteSummary summary_;
};

TEST_F(CollectionWriter, EveryColmapObservationReprojectsWithinAThousandthOfAPixel) {
  const io::ColmapModel model = io::read_colmap_model(folder() / "sparse");
  EXPECT_NO_THROW(model.check_consistency("sparse"));
  ASSERT_EQ(model.images.size(), 4u);
  ASSERT_EQ(model.points.size(), summary_.points);
  ASSERT_GT(summary_.points, 200u);
  const io::ColmapCamera& camera = model.cameras.at(1);
  EXPECT_EQ(camera.model, io::ColmapCameraModel::kPinhole);
  // The library camera of the COLMAP one is the one rendered.
  EXPECT_EQ(camera.pinhole().cx, camera_.cx);
  EXPECT_EQ(camera.pinhole().fx, camera_.fx);
  std::size_t observations = 0;
  for (const auto& [id, point] : model.points) {
    ASSERT_GE(point.track.size(), 2u);
    for (const io::ColmapTrackElement& element : point.track) {
      const io::ColmapImage& image = model.images.at(element.image_id);
      const Vector2d projected = camera.project(image.camera_from_world * point.xyz);
      EXPECT_LT((projected - image.points2d.at(element.point2d_index).xy).norm(), 1e-3);
      ++observations;
    }
  }
  EXPECT_EQ(observations, summary_.observations);
  for (const auto& [id, image] : model.images) {
    EXPECT_TRUE(fs::is_regular_file(folder() / "images" / image.name)) << image.name;
    const Rigid3d& truth = (*views_)[id - 1].world_from_camera;
    EXPECT_TRUE(image.world_from_camera().isApprox(truth, 1e-9));
  }
}

TEST_F(CollectionWriter, LayersDepthAndLightingFiles) {
  const CollectionView& view = (*views_)[1];
  const RenderedFrame frame = render(facade_scene({3}), view.lighting, camera_, view.world_from_camera);
  const ImageF depth = io::read_depth(folder() / "depth" / (view.name + ".png"), 1000.0);
  const ImageF shading = io::read_image(folder() / "shading" / (view.name + ".exr"));
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      EXPECT_LE(std::abs(depth(x, y) - frame.depth(x, y)), 0.5f / 1000.0f + 1e-5f);
      EXPECT_NEAR(shading(x, y, 0), frame.shading(x, y, 0), half_tolerance(frame.shading(x, y, 0)));
    }
  std::ifstream in(folder() / "cameras.json");
  const nlohmann::json cameras = nlohmann::json::parse(in);
  EXPECT_EQ(cameras["fx"].get<float>(), camera_.fx);
  ASSERT_EQ(cameras["views"].size(), 4u);
  const auto& lighting = cameras["views"][1]["lighting"];
  EXPECT_EQ(lighting["kind"], view.lighting_kind);
  EXPECT_NEAR(lighting["sun_direction_world"][2].get<float>(), view.lighting.directional_lights[0].direction.z(), 1e-6f);
  const auto& t_wc = cameras["views"][1]["T_wc"];
  EXPECT_NEAR(t_wc[0][3].get<double>(), view.world_from_camera.translation().x(), 1e-12);
}

}  // namespace
}  // namespace intrinsic::synth
