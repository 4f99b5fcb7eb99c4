#include "intrinsic/collection/collection_loader.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>

#include <gtest/gtest.h>

#include "collection/scene_fixture.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/pyramid.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/ply.hpp"
#include "support/test_support.hpp"

namespace intrinsic::collection {
namespace {

using intrinsic::test::TempDir;

// Every camera of the model made SIMPLE_RADIAL with radial coefficient k.
void make_radial(io::ColmapModel& model, double k) {
  for (auto& [id, camera] : model.cameras) {
    camera.params = {camera.params[0], camera.params[2], camera.params[3], k};
    camera.model = io::ColmapCameraModel::kSimpleRadial;
  }
}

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
  EXPECT_FALSE(summary.distorted);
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

// Non-finite pixels are counted per photo and read as black before the resize, so that the
// 2x2 blocks around them average the finite pixels with black, and no NaN reaches the solver.
TEST(CollectionLoader, CountsNonFinitePixelsAndReadsThemAsBlack) {
  auto rendered = test::render_collection({.photos = 3, .width = 48, .height = 36, .focal = 40.0f});
  ImageF& radiance = rendered.photos[1].radiance;
  const std::array<float, 3> pixel{radiance(11, 7, 0), radiance(11, 7, 1), radiance(11, 7, 2)};
  radiance(10, 6, 0) = std::numeric_limits<float>::quiet_NaN();
  radiance(30, 20, 2) = -std::numeric_limits<float>::infinity();
  radiance(31, 20, 1) = std::numeric_limits<float>::infinity();
  TempDir dir;
  const io::ColmapModel model = write_collection(rendered, dir);
  LoadOptions options;
  options.max_size = 24;
  LoadSummary summary;
  const PhotoCollection collection = load_photo_collection(model, dir.path(), options, &summary);
  EXPECT_EQ(summary.non_finite_pixels, (std::map<std::string, std::int64_t>{{"photo_1.exr", 3}}));
  for (const float value : collection.photos[1].radiance.values()) ASSERT_TRUE(std::isfinite(value));
  // Working pixel (5, 3) averages file pixels (10..11, 6..7), one of them black.
  const float expected = (radiance(11, 6, 1) + pixel[1] + radiance(10, 7, 1)) / 4.0f;
  EXPECT_NEAR(collection.photos[1].radiance(5, 3, 1), expected, 1e-6f);
}

TEST(CollectionLoader, BringsAnotherImageOfAPhotoToItsWorkingGeometry) {
  // Cameras with radial distortion and photos resized to half: an image at the photo file's
  // geometry (here the file itself) comes out as the loader's photo, pixel for pixel.
  const auto rendered = test::render_collection({.photos = 3, .width = 48, .height = 36, .focal = 40.0f});
  TempDir dir;
  io::ColmapModel model = write_collection(rendered, dir);
  make_radial(model, -0.1);
  LoadOptions options;
  options.max_size = 24;
  LoadSummary summary;
  const PhotoCollection collection = load_photo_collection(model, dir.path(), options, &summary);
  EXPECT_TRUE(summary.distorted);
  for (const CollectionPhoto& photo : collection.photos) {
    const io::ColmapCamera& camera = model.cameras.at(model.images.at(photo.image_id).camera_id);
    const ImageF working = to_working_geometry(io::read_rgb(dir / photo.name), camera, photo);
    EXPECT_EQ(intrinsic::test::max_abs_difference(working, photo.radiance), 0.0) << photo.name;
    EXPECT_THROW(to_working_geometry(ImageF(47, 36, 3), camera, photo), InvalidArgument);
  }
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

// COLMAP's fused.ply.vis: uint64 point count, then per point a uint32 count and the indices.
void write_vis(const std::filesystem::path& path, const std::vector<std::vector<std::uint32_t>>& visibility) {
  std::ofstream out(path, std::ios::binary);
  const std::uint64_t count = visibility.size();
  out.write(reinterpret_cast<const char*>(&count), sizeof count);
  for (const auto& seen : visibility) {
    const std::uint32_t n = static_cast<std::uint32_t>(seen.size());
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(seen.data()), static_cast<std::streamsize>(n * sizeof(std::uint32_t)));
  }
}

TEST(CollectionLoader, UsesDenseFusedPointsAndTheirVisibility) {
  const auto rendered = test::render_collection({.photos = 4, .width = 48, .height = 36, .focal = 40.0f});
  TempDir dir;
  const io::ColmapModel model = write_collection(rendered, dir);
  // Every other point of the scene as a dense cloud; .vis indices are positions in the model's
  // image order, not image ids.
  const std::vector<std::uint32_t> order = model.ordered_image_ids();
  io::PlyMesh fused;
  std::vector<std::vector<std::uint32_t>> vis;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < rendered.points.size(); i += 2) {
    kept.push_back(i);
    fused.positions.push_back(rendered.points[i]);
    fused.normals.push_back(Eigen::Vector3f::UnitZ());
    fused.colors.push_back(io::Color8(128, 128, 128));
    std::vector<std::uint32_t> seen;
    for (const int k : rendered.visibility[i]) {
      const auto at = std::find(order.begin(), order.end(), rendered.photos[k].image_id);
      seen.push_back(static_cast<std::uint32_t>(at - order.begin()));
    }
    vis.push_back(seen);
  }
  io::write_ply(dir / "fused.ply", fused);
  write_vis(dir / "fused.ply.vis", vis);
  LoadOptions options;
  options.dense_points = dir / "fused.ply";
  const PhotoCollection collection = load_photo_collection(model, dir.path(), options);
  const PhotoCollection reference = rendered.collection({0, 1, 2, 3});
  std::size_t compared = 0;
  for (std::size_t j = 0; j < kept.size(); ++j) {
    if (reference.observations[kept[j]].empty()) continue;  // unseen points are dropped by both
    ASSERT_LT(compared, collection.points.size());
    EXPECT_EQ(collection.points[compared], rendered.points[kept[j]]);
    ASSERT_EQ(collection.observations[compared].size(), reference.observations[kept[j]].size());
    for (std::size_t o = 0; o < collection.observations[compared].size(); ++o) {
      EXPECT_EQ(collection.observations[compared][o].photo, reference.observations[kept[j]][o].photo);
      EXPECT_EQ(collection.observations[compared][o].pixel, reference.observations[kept[j]][o].pixel);
    }
    ++compared;
  }
  EXPECT_EQ(compared, collection.points.size());
  EXPECT_GT(compared, 10u);

  // A visibility index past the model's images is a parse error naming the .vis file.
  vis.front().push_back(static_cast<std::uint32_t>(order.size()));
  write_vis(dir / "fused.ply.vis", vis);
  try {
    load_photo_collection(model, dir.path(), options);
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("fused.ply.vis"), std::string::npos) << e.what();
  }
  std::filesystem::remove(dir / "fused.ply.vis");
  EXPECT_THROW(load_photo_collection(model, dir.path(), options), IoError);
}

TEST(CollectionLoader, LinearisesEightBitPhotosWithGamma22OrSrgb) {
  const auto rendered = test::render_collection({.photos = 3, .width = 32, .height = 24, .focal = 27.0f});
  TempDir dir;
  io::ColmapModel model = test::colmap_model(rendered);
  // 8-bit PNGs with the code value 100 everywhere (written as that linear value under sRGB).
  const float code = 100.0f / 255.0f;
  for (auto& [id, image] : model.images) {
    image.name = "photo_" + std::to_string(id) + ".png";
    io::write_png(dir / image.name, ImageF(32, 24, 3, srgb_to_linear(code)), ColorEncoding::kSrgb);
  }
  LoadOptions gamma;
  const PhotoCollection by_gamma = load_photo_collection(model, dir.path(), gamma);
  EXPECT_NEAR(by_gamma.photos[0].radiance(5, 5, 1), std::pow(code, 2.2f), 1e-5);
  LoadOptions srgb;
  srgb.encoding = ColorEncoding::kSrgb;
  const PhotoCollection by_srgb = load_photo_collection(model, dir.path(), srgb);
  EXPECT_NEAR(by_srgb.photos[0].radiance(5, 5, 1), srgb_to_linear(code), 1e-5);
}

// The real binary model of the external data set colmap-statuette (undistorted PINHOLE cameras;
// five registered photos are held out of the folder).
TEST(CollectionLoader, ReadsTheBinaryModelOfARealReconstruction) {
  const intrinsic::test::TestData data("colmap-statuette");
  if (!data) GTEST_SKIP() << data.missing();
  const std::filesystem::path model = *data / "dense" / "0" / "sparse";
  const std::filesystem::path images = *data / "dense" / "0" / "images";
  try {
    load_photo_collection(model, images);
    FAIL() << "expected IoError for the held-out photos";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("DSC_5287.jpg"), std::string::npos) << e.what();
  }
  LoadOptions options;
  options.max_size = 100;
  options.skip_missing_images = true;
  LoadSummary summary;
  const PhotoCollection collection = load_photo_collection(model, images, options, &summary);
  EXPECT_EQ(collection.photos.size(), 18u);
  EXPECT_EQ(summary.missing_images.size(), 5u);
  EXPECT_EQ(summary.points_in_model, 1443u);
  EXPECT_FALSE(summary.distorted);
  EXPECT_EQ(collection.photos[0].radiance.width(), 100);
  EXPECT_GT(collection.points.size(), 1000u);
}

TEST(CollectionLoader, ProjectsPointsThroughTheLensModel) {
  // A SIMPLE_RADIAL camera with strong distortion and photos resized to half: each point's
  // pixel is COLMAP's distorted projection, computed here by hand, scaled to the working size;
  // the photo itself is only resized.
  const auto rendered = test::render_collection({.photos = 3, .width = 48, .height = 36, .focal = 40.0f});
  TempDir dir;
  io::ColmapModel model = write_collection(rendered, dir);
  const double k = -0.15;
  make_radial(model, k);
  LoadOptions options;
  options.max_size = 24;
  const PhotoCollection collection = load_photo_collection(model, dir.path(), options);
  std::size_t distorted_pixels = 0, observations = 0;
  for (std::size_t i = 0; i < collection.points.size(); ++i)
    for (const PointObservation& o : collection.observations[i]) {
      const CollectionPhoto& photo = collection.photos[o.photo];
      ASSERT_TRUE(photo.lens.has_value());
      const io::ColmapCamera& camera = model.cameras.at(model.images.at(photo.image_id).camera_id);
      const Eigen::Vector3d c = photo.world_from_camera.inverse() * collection.points[i].cast<double>();
      const double u = c.x() / c.z(), v = c.y() / c.z(), d = 1.0 + k * (u * u + v * v);
      const double f = camera.params[0], cx = camera.params[1], cy = camera.params[2];
      // COLMAP's pixel edges at integers, halved, then this library's centres at integers.
      const long x = std::lround((f * u * d + cx) * 0.5 - 0.5), y = std::lround((f * v * d + cy) * 0.5 - 0.5);
      EXPECT_EQ(o.pixel, x + y * photo.camera.width) << "point " << i << " photo " << o.photo;
      const long x0 = std::lround((f * u + cx) * 0.5 - 0.5), y0 = std::lround((f * v + cy) * 0.5 - 0.5);
      distorted_pixels += x0 != x || y0 != y;
      ++observations;
    }
  // The distortion moves a share of the points to other pixels, so the check above is not moot.
  EXPECT_GT(distorted_pixels, observations / 10);
  for (const CollectionPhoto& photo : collection.photos)
    EXPECT_EQ(intrinsic::test::max_abs_difference(
                  photo.radiance, resize_area(io::read_rgb(dir / photo.name), photo.camera.width, photo.camera.height)),
              0.0);
}

}  // namespace
}  // namespace intrinsic::collection
