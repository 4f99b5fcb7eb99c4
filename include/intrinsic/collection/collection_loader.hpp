#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "intrinsic/collection/photo_collection.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/io/colmap.hpp"

namespace intrinsic::collection {

struct LoadOptions {
  // Photos are resampled (area averaging) so that their long side is at most this many pixels.
  int max_size = 640;
  // How 8-bit pixel values map to linear radiance: a 2.2 power law, as the paper assumes for
  // JPEG photos; kSrgb for the sRGB curve. Float files (EXR) are always taken as linear.
  ColorEncoding encoding = ColorEncoding::kGamma22;
  // Names (as in the model) of the photos to decompose; empty: every photo.
  std::vector<std::string> decompose;
  // Registered images whose file is missing are an error unless this is set; then they are
  // left out (their observations dropped) and counted in LoadSummary::missing_images.
  bool skip_missing_images = false;
  // COLMAP's dense fused.ply (with fused.ply.vis beside it) to use instead of the sparse
  // model's points. Its visibility indices refer to the model's images in file order, so the
  // model must be the dense workspace's sparse model (dense/N/sparse).
  std::optional<std::filesystem::path> dense_points;

  void validate() const;  // throws InvalidArgument naming the bad field
};

struct LoadSummary {
  std::vector<std::string> missing_images;  // with skip_missing_images
  std::size_t points_in_model = 0;
  std::size_t points_without_observations = 0;  // dropped: no photo sees them at the working size
  bool distorted = false;  // some camera has lens distortion (applied when projecting points)
  // Per photo name with any: pixels of its file with a NaN or infinite channel, read as black
  // (io::blacken_non_finite) before resizing, so they take part in no ratio or pair term.
  std::map<std::string, std::int64_t> non_finite_pixels;
};

// Photos at the working size, at their files' geometry (area-resized; a camera's lens
// distortion, radial or OpenCV, is kept in CollectionPhoto::lens and applied when points
// project), and the model's points (or the dense points) with their visibility. The photos are
// in the model's image order (ordered_image_ids()). Errors: InvalidArgument when the model has
// no registered images, a name in `decompose` is not a registered image, or no point is seen by
// any photo; IoError listing the registered images missing from `images_dir` (unless
// skip_missing_images); ParseError from the model reader for points that name images the model
// does not have.
PhotoCollection load_photo_collection(const io::ColmapModel& model, const std::filesystem::path& images_dir,
                                      const LoadOptions& options = {}, LoadSummary* summary = nullptr);

// Reads the model (text or binary) from `model_dir` first.
PhotoCollection load_photo_collection(const std::filesystem::path& model_dir, const std::filesystem::path& images_dir,
                                      const LoadOptions& options = {}, LoadSummary* summary = nullptr);

// An image at a photo's original geometry (its camera's size), such as another method's
// decomposition of the photo's file or ground truth, brought to the photo's working geometry as
// load_photo_collection brings the photo: area-resized to photo.camera's size. Throws
// InvalidArgument when the image is not the camera's size.
ImageF to_working_geometry(const ImageF& image, const io::ColmapCamera& camera, const CollectionPhoto& photo);

}  // namespace intrinsic::collection
