// The per-photo system's last step (lib/collection internals): pixels of a solution with a
// channel that is not positive take the grey target, here the luminance, computed by hand.
#include <gtest/gtest.h>

#include "image_system.hpp"

namespace intrinsic::collection::detail {
namespace {

TEST(ImageSystem, SetsPixelsThatAreNotPositiveToTheGreyTarget) {
  CollectionPhoto photo;
  photo.name = "photo";
  photo.camera.width = 6;
  photo.camera.height = 5;
  photo.camera.fx = photo.camera.fy = 5.0f;
  photo.camera.cx = 2.5f;
  photo.camera.cy = 2.0f;
  photo.radiance = ImageF(6, 5, 3);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 6; ++x)
      for (int c = 0; c < 3; ++c) photo.radiance(x, y, c) = 0.1f * static_cast<float>(1 + x + c) + 0.05f * static_cast<float>(y);
  const PhotoCollection collection =
      make_photo_collection({photo}, {Eigen::Vector3f(0.0f, 0.0f, 2.0f)}, {{0}}, {0});
  IlluminationOptions options;
  options.grey_target = GreyTarget::kLuminance;
  const CollectionTerms terms = build_terms(collection, {}, {}, options);
  const ImageSystem system(collection.photos[0], 0, terms, options);

  ImageF illumination(6, 5, 3, 0.7f);
  illumination(1, 1, 0) = -0.2f;
  illumination(4, 2, 2) = 0.0f;
  illumination(5, 4, 1) = -3.0f;
  const ImageF before = illumination;
  EXPECT_EQ(system.replace_non_positive(illumination), 3u);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 6; ++x)
      for (int c = 0; c < 3; ++c) {
        const float luminance = (photo.radiance(x, y, 0) + photo.radiance(x, y, 1) + photo.radiance(x, y, 2)) / 3.0f;
        const bool positive = before(x, y, 0) > 0.0f && before(x, y, 1) > 0.0f && before(x, y, 2) > 0.0f;
        const float expected = positive ? before(x, y, c) : luminance;
        EXPECT_FLOAT_EQ(illumination(x, y, c), expected) << x << " " << y << " " << c;
      }
}

}  // namespace
}  // namespace intrinsic::collection::detail
