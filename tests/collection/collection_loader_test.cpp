#include "intrinsic/collection/collection_loader.hpp"

#include <gtest/gtest.h>

#include "collection/scene_fixture.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/io/image_io.hpp"
#include "support/test_support.hpp"

namespace intrinsic::collection {
namespace {

using intrinsic::test::TempDir;

// The rendered photos as linear EXRs (float) and the exact model, in `dir`.
io::ColmapModel write_collection(const test::RenderedCollection& rendered, const TempDir& dir) {
  for (const CollectionPhoto& photo : rendered.photos) io::write_exr(dir / photo.name, photo.radiance, {}, false);
  return test::colmap_model(rendered);
}

TEST(CollectionLoader, ReadsPhotosPointsAndVisibilityFromAModel) {
  const auto rendered = test::render_collection({.photos = 4, .width = 48, .height = 36, .focal = 40.0f});
  TempDir dir;
  const io::ColmapModel model = write_collection(rendered, dir);
  LoadOptions options;
  options.decompose = {"photo_1.exr", "photo_3.exr"};
  LoadSummary summary;
  const PhotoCollection collection = load_photo_collection(model, dir.path(), options, &summary);
  ASSERT_EQ(collection.photos.size(), 4u);
  EXPECT_EQ(collection.decomposed, (std::vector<int>{1, 3}));
  EXPECT_FALSE(summary.undistorted);
  EXPECT_EQ(collection.points.size(), rendered.points.size());
  // Same photos (EXR is linear: exact), same cameras and pixels as the in-memory collection.
  const PhotoCollection reference = rendered.collection({1, 3});
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(intrinsic::test::max_abs_difference(collection.photos[k].radiance, reference.photos[k].radiance), 0.0);
    EXPECT_NEAR(collection.photos[k].camera.cx, reference.photos[k].camera.cx, 1e-5);
  }
  for (std::size_t i = 0; i < collection.points.size(); ++i) {
    ASSERT_EQ(collection.observations[i].size(), reference.observations[i].size());
    for (std::size_t j = 0; j < collection.observations[i].size(); ++j)
      EXPECT_EQ(collection.observations[i][j].pixel, reference.observations[i][j].pixel);
  }
}

TEST(CollectionLoader, ResizesToMaxSizeAndScalesTheCamera) {
  const auto rendered = test::render_collection({.photos = 3, .width = 48, .height = 36, .focal = 40.0f});
  TempDir dir;
  const io::ColmapModel model = write_collection(rendered, dir);
  LoadOptions options;
  options.max_size = 24;
  const PhotoCollection collection = load_photo_collection(model, dir.path(), options);
  EXPECT_EQ(collection.photos[0].radiance.width(), 24);
  EXPECT_EQ(collection.photos[0].radiance.height(), 18);
  EXPECT_FLOAT_EQ(collection.photos[0].camera.fx, 20.0f);
  EXPECT_FLOAT_EQ(collection.photos[0].camera.cx, 11.5f);
  EXPECT_EQ(collection.decomposed.size(), 3u);
}

TEST(CollectionLoader, ClearErrorsForMissingImagesEmptyModelsAndUnknownNames) {
  const auto rendered = test::render_collection({.photos = 3, .width = 32, .height = 24, .focal = 27.0f});
  TempDir dir;
  const io::ColmapModel model = write_collection(rendered, dir);
  std::filesystem::remove(dir / "photo_1.exr");
  try {
    load_photo_collection(model, dir.path());
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("photo_1.exr"), std::string::npos) << e.what();
  }
  LoadOptions skip;
  skip.skip_missing_images = true;
  LoadSummary summary;
  const PhotoCollection collection = load_photo_collection(model, dir.path(), skip, &summary);
  EXPECT_EQ(collection.photos.size(), 2u);
  EXPECT_EQ(summary.missing_images, (std::vector<std::string>{"photo_1.exr"}));

  LoadOptions unknown;
  unknown.decompose = {"nope.png"};
  EXPECT_THROW(load_photo_collection(model, dir.path(), unknown), InvalidArgument);

  io::ColmapModel empty;
  empty.cameras = model.cameras;
  EXPECT_THROW(load_photo_collection(empty, dir.path()), InvalidArgument);

  // A track naming an image the model does not have.
  io::ColmapModel broken = model;
  broken.points.begin()->second.track.push_back({99, 0});
  EXPECT_THROW(load_photo_collection(broken, dir.path()), ParseError);
}

TEST(CollectionLoader, UndistortsThroughTheCameraModel) {
  // Pixel values that encode their own coordinates: after undistortion, output pixel (u, v)
  // holds the coordinates COLMAP's model projects the ray of (u, v) to.
  io::ColmapCamera camera;
  camera.model = io::ColmapCameraModel::kSimpleRadial;
  camera.width = 40;
  camera.height = 30;
  camera.params = {30.0, 20.0, 15.0, -0.15};
  ImageF coordinates(40, 30, 3);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      coordinates(x, y, 0) = static_cast<float>(x);
      coordinates(x, y, 1) = static_cast<float>(y);
    }
  const ImageF undistorted = undistort(coordinates, camera);
  const PinholeCamera pinhole = camera.pinhole();
  for (int y = 5; y < 25; y += 4)
    for (int x = 5; x < 35; x += 5) {
      const Eigen::Vector2d source =
          camera.project(pinhole.ray(static_cast<float>(x), static_cast<float>(y)).cast<double>()).array() - 0.5;
      EXPECT_NEAR(undistorted(x, y, 0), source.x(), 1e-4);
      EXPECT_NEAR(undistorted(x, y, 1), source.y(), 1e-4);
    }
}

}  // namespace
}  // namespace intrinsic::collection
