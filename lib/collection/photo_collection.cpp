#include "intrinsic/collection/photo_collection.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic::collection {

int CollectionPhoto::pixel_of(const Eigen::Vector3f& world_point) const {
  const Eigen::Vector3f in_camera = (world_from_camera.inverse() * world_point.cast<double>()).cast<float>();
  if (!(in_camera.z() > 0.0f)) return -1;
  // Through the lens at the file's size, then scaled: COLMAP puts pixel edges at integers, so
  // scaling to the working size is a plain product.
  const auto through_lens = [&]() -> Eigen::Vector2f {
    const Eigen::Vector2d at_file = lens->project(in_camera.cast<double>());
    return Eigen::Vector2d(at_file.x() * camera.width / lens->width - io::kColmapPixelOffset,
                           at_file.y() * camera.height / lens->height - io::kColmapPixelOffset)
        .cast<float>();
  };
  const Eigen::Vector2f pixel = lens ? through_lens() : camera.project(in_camera);
  if (!camera.contains(pixel)) return -1;
  const int x = static_cast<int>(std::lround(pixel.x()));
  const int y = static_cast<int>(std::lround(pixel.y()));
  if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) return -1;
  return x + y * camera.width;
}

namespace {

void validate_photo(const CollectionPhoto& photo, std::size_t index) {
  const std::string what = "photo " + std::to_string(index) + " (" + photo.name + ")";
  photo.camera.validate();
  if (photo.lens)
    require(photo.lens->width > 0 && photo.lens->height > 0, what + ": its lens camera has no size");
  require(photo.radiance.channels() == 3, what + ": radiance must have 3 channels");
  require(photo.radiance.same_size(photo.camera.width, photo.camera.height),
          what + ": radiance size differs from its camera's");
  if (!photo.shading_prior.empty()) {
    require(photo.shading_prior.channels() == 1 || photo.shading_prior.channels() == 3,
            what + ": shading prior must have 1 or 3 channels");
    require(photo.shading_prior.same_size(photo.camera.width, photo.camera.height),
            what + ": shading prior size differs from its camera's");
  }
}

}  // namespace

void PhotoCollection::validate() const {
  for (std::size_t k = 0; k < photos.size(); ++k) validate_photo(photos[k], k);
  require(observations.size() == points.size(), "PhotoCollection: observations must have one list per point");
  for (std::size_t i = 0; i < observations.size(); ++i)
    for (const PointObservation& o : observations[i]) {
      // The message only on failure: dense models have millions of observations.
      const auto what = [&] {
        return "PhotoCollection: point " + std::to_string(i) + ": observation in photo " + std::to_string(o.photo);
      };
      if (o.photo < 0 || o.photo >= static_cast<int>(photos.size())) throw InvalidArgument(what() + " out of range");
      if (o.pixel < 0 || static_cast<std::size_t>(o.pixel) >= photos[o.photo].radiance.pixel_count())
        throw InvalidArgument(what() + ": pixel out of range");
    }
  require(!decomposed.empty(), "PhotoCollection: decomposed is empty");
  for (std::size_t k = 0; k < decomposed.size(); ++k) {
    require(decomposed[k] >= 0 && decomposed[k] < static_cast<int>(photos.size()),
            "PhotoCollection: decomposed[" + std::to_string(k) + "] out of range");
    require(k == 0 || decomposed[k] > decomposed[k - 1], "PhotoCollection: decomposed must be ascending and distinct");
  }
}

PhotoCollection make_photo_collection(std::vector<CollectionPhoto> photos, std::vector<Eigen::Vector3f> points,
                                      const std::vector<std::vector<int>>& visibility, std::vector<int> decomposed) {
  require(visibility.size() == points.size(), "make_photo_collection: visibility must have one list per point");
  for (std::size_t k = 0; k < photos.size(); ++k) validate_photo(photos[k], k);
  PhotoCollection collection;
  collection.observations.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::vector<int> seen = visibility[i];
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    for (const int k : seen) {
      if (k < 0 || k >= static_cast<int>(photos.size()))
        throw InvalidArgument("make_photo_collection: point " + std::to_string(i) + " names photo " + std::to_string(k) +
                              ", out of range");
      const int pixel = photos[k].pixel_of(points[i]);
      if (pixel >= 0) collection.observations[i].push_back({k, pixel});
    }
  }
  collection.photos = std::move(photos);
  collection.points = std::move(points);
  std::sort(decomposed.begin(), decomposed.end());
  collection.decomposed = std::move(decomposed);
  collection.validate();
  return collection;
}

std::vector<int> decomposed_slots(const PhotoCollection& collection) {
  std::vector<int> slots(collection.photos.size(), -1);
  for (std::size_t k = 0; k < collection.decomposed.size(); ++k) slots[collection.decomposed[k]] = static_cast<int>(k);
  return slots;
}

}  // namespace intrinsic::collection
