#include "intrinsic/collection/collection_loader.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/pyramid.hpp"
#include "intrinsic/io/image_io.hpp"

namespace intrinsic::collection {

void LoadOptions::validate() const {
  require(max_size >= 8, "LoadOptions.max_size must be >= 8");
}

namespace {

// Grey is broadcast to RGB; alpha is dropped.
ImageF to_rgb(const ImageF& image) {
  if (image.channels() == 3) return image;
  ImageF rgb(image.width(), image.height(), 3);
  const int colour = image.channels() >= 3 ? 3 : 1;
  for (std::size_t i = 0; i < image.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) rgb.data()[i * 3 + c] = image.data()[i * image.channels() + (colour == 3 ? c : 0)];
  return rgb;
}

// Area-resized to width x height; the lens distortion stays, the projection applies it.
ImageF resize_to_working(ImageF pixels, int width, int height) {
  if (pixels.width() != width || pixels.height() != height) pixels = resize_area(pixels, width, height);
  return pixels;
}

// Sets `non_finite` to the pixels of the file read as black.
CollectionPhoto load_photo(const io::ColmapModel& model, const io::ColmapImage& image, const std::filesystem::path& file,
                           const LoadOptions& options, std::int64_t& non_finite) {
  const io::ColmapCamera& camera = model.cameras.at(image.camera_id);
  const io::ImageInfo info = io::read_image_info(file);
  ImageF pixels = to_rgb(io::read_image(file, info.is_float ? std::optional<ColorEncoding>() : options.encoding));
  non_finite = io::blacken_non_finite(pixels);  // before area averaging spreads them
  if (pixels.width() != camera.width || pixels.height() != camera.height)
    throw InvalidArgument(file.string() + " is " + std::to_string(pixels.width()) + "x" + std::to_string(pixels.height()) +
                          " but its camera " + std::to_string(camera.id) + " is " + std::to_string(camera.width) + "x" +
                          std::to_string(camera.height));
  PinholeCamera pinhole = camera.pinhole();
  const double scale = std::min(1.0, static_cast<double>(options.max_size) / std::max(camera.width, camera.height));
  if (scale < 1.0) {
    const int width = std::max(1, static_cast<int>(std::lround(camera.width * scale)));
    const int height = std::max(1, static_cast<int>(std::lround(camera.height * scale)));
    pinhole = pinhole.resized(width, height);
  }
  CollectionPhoto photo;
  photo.image_id = image.id;
  photo.name = image.name;
  photo.camera = pinhole;
  if (camera.has_distortion()) photo.lens = camera;
  photo.world_from_camera = image.world_from_camera();
  photo.radiance = resize_to_working(std::move(pixels), pinhole.width, pinhole.height);
  return photo;
}

}  // namespace

ImageF to_working_geometry(const ImageF& image, const io::ColmapCamera& camera, const CollectionPhoto& photo) {
  if (image.width() != camera.width || image.height() != camera.height)
    throw InvalidArgument(photo.name + ": an image of " + std::to_string(image.width()) + "x" +
                          std::to_string(image.height()) + " for camera " + std::to_string(camera.id) + " of " +
                          std::to_string(camera.width) + "x" + std::to_string(camera.height));
  return resize_to_working(image, photo.camera.width, photo.camera.height);
}

PhotoCollection load_photo_collection(const io::ColmapModel& model, const std::filesystem::path& images_dir,
                                      const LoadOptions& options, LoadSummary* summary) {
  options.validate();
  model.check_consistency("model");
  if (model.images.empty()) throw InvalidArgument("the COLMAP model has no registered images");
  LoadSummary local;
  LoadSummary& info = summary ? *summary : local;
  info = {};

  const std::set<std::string> wanted(options.decompose.begin(), options.decompose.end());
  for (const std::string& name : wanted)
    if (!model.find_image(name)) throw InvalidArgument("decompose: " + name + " is not a registered image of the model");

  const std::vector<std::uint32_t> order = model.ordered_image_ids();
  std::vector<std::uint32_t> present;
  for (const std::uint32_t id : order) {
    const std::filesystem::path file = images_dir / model.images.at(id).name;
    if (std::filesystem::is_regular_file(file)) present.push_back(id);
    else info.missing_images.push_back(model.images.at(id).name);
  }
  if (!info.missing_images.empty() && !options.skip_missing_images) {
    std::string list;
    for (std::size_t i = 0; i < info.missing_images.size(); ++i)
      list += (i ? ", " : "") + info.missing_images[i];
    throw IoError(std::to_string(info.missing_images.size()) + " of " + std::to_string(order.size()) +
                  " registered images are missing from " + images_dir.string() + ": " + list +
                  " (skip them with skip_missing_images / --skip-missing-images)");
  }
  if (present.empty()) throw IoError("none of the registered images is in " + images_dir.string());

  for (const std::string& name : wanted) {
    const io::ColmapImage* image = model.find_image(name);
    if (std::find(present.begin(), present.end(), image->id) == present.end())
      throw IoError("decompose: " + name + " is missing from " + images_dir.string());
  }

  std::vector<CollectionPhoto> photos(present.size());
  std::vector<std::int64_t> non_finite(present.size(), 0);
  parallel_for(
      static_cast<std::int64_t>(present.size()),
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k) {
          const io::ColmapImage& image = model.images.at(present[k]);
          photos[k] = load_photo(model, image, images_dir / image.name, options, non_finite[k]);
        }
      },
      1);
  for (std::size_t k = 0; k < present.size(); ++k)
    if (non_finite[k] > 0) info.non_finite_pixels[photos[k].name] = non_finite[k];
  info.distorted = std::any_of(photos.begin(), photos.end(), [](const CollectionPhoto& p) { return p.lens.has_value(); });

  std::map<std::uint32_t, int> photo_of_id;
  for (std::size_t k = 0; k < present.size(); ++k) photo_of_id[present[k]] = static_cast<int>(k);
  std::vector<int> decomposed;
  for (std::size_t k = 0; k < present.size(); ++k)
    if (wanted.empty() || wanted.contains(photos[k].name)) decomposed.push_back(static_cast<int>(k));

  std::vector<Eigen::Vector3f> points;
  std::vector<std::vector<int>> visibility;
  if (options.dense_points) {
    const io::ColmapDensePoints dense = io::read_colmap_fused(*options.dense_points);
    if (dense.visibility.empty())
      throw IoError(options.dense_points->string() + ": no .vis file beside it; point visibility is needed");
    for (std::size_t i = 0; i < dense.positions.size(); ++i) {
      std::vector<int> seen;
      for (const std::uint32_t index : dense.visibility[i]) {
        if (index >= order.size())
          throw ParseError(options.dense_points->string() + ".vis",
                           "point " + std::to_string(i) + " names image index " + std::to_string(index) + " but the model has " +
                               std::to_string(order.size()) + " images");
        const auto photo = photo_of_id.find(order[index]);
        if (photo != photo_of_id.end()) seen.push_back(photo->second);
      }
      points.push_back(dense.positions[i]);
      visibility.push_back(std::move(seen));
    }
  } else {
    for (const auto& [id, point] : model.points) {
      std::vector<int> seen;
      for (const io::ColmapTrackElement& element : point.track) {
        const auto photo = photo_of_id.find(element.image_id);
        if (photo != photo_of_id.end()) seen.push_back(photo->second);
      }
      points.push_back(point.xyz.cast<float>());
      visibility.push_back(std::move(seen));
    }
  }
  info.points_in_model = points.size();
  PhotoCollection collection =
      make_photo_collection(std::move(photos), std::move(points), visibility, std::move(decomposed));

  // Points no photo sees at the working size carry no information.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < collection.points.size(); ++i) {
    if (collection.observations[i].empty()) continue;
    if (kept != i) {
      collection.points[kept] = collection.points[i];
      collection.observations[kept] = std::move(collection.observations[i]);
    }
    ++kept;
  }
  info.points_without_observations = collection.points.size() - kept;
  collection.points.resize(kept);
  collection.observations.resize(kept);
  if (kept == 0) throw InvalidArgument("no 3D point of the model is seen by any loaded photo");
  return collection;
}

PhotoCollection load_photo_collection(const std::filesystem::path& model_dir, const std::filesystem::path& images_dir,
                                      const LoadOptions& options, LoadSummary* summary) {
  return load_photo_collection(io::read_colmap_model(model_dir), images_dir, options, summary);
}

}  // namespace intrinsic::collection
