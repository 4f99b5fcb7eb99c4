#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/io/colmap.hpp"

namespace intrinsic::collection {

// One photo of a collection at the working resolution: linear RGB radiance at its file's
// geometry (resized, not resampled through the lens model) and its camera.
struct CollectionPhoto {
  std::uint32_t image_id = 0;  // the COLMAP image id (0 when not from a model)
  std::string name;
  // The pinhole part of the camera at the working size; without `lens`, the whole camera.
  PinholeCamera camera;
  // When the photo's camera has lens distortion: that COLMAP camera, at the file's size. Points
  // project through it and the pixel scales to the working size, so the layers stay aligned
  // with the photo and no pixel is interpolated.
  std::optional<io::ColmapCamera> lens;
  Rigid3d world_from_camera = Rigid3d::Identity();
  ImageF radiance;  // 3 channels, linear, camera.width x camera.height
  // Optional: another method's shading of this photo (1 channel, or 3 whose mean is taken), at
  // the camera's size: the grey term's target with GreyTarget::kShadingPrior.
  ImageF shading_prior;

  Eigen::Vector3f centre() const { return world_from_camera.translation().cast<float>(); }
  // The pixel (x + y·width) nearest to the projection of a world point, or -1 when the point is
  // behind the camera or projects outside the image.
  int pixel_of(const Eigen::Vector3f& world_point) const;
  Eigen::Vector3f radiance_at(int pixel) const {
    const float* v = radiance.data() + static_cast<std::size_t>(pixel) * 3;
    return {v[0], v[1], v[2]};
  }
};

// Where a photo sees a 3D point.
struct PointObservation {
  int photo = 0;  // index into PhotoCollection::photos
  int pixel = 0;  // x + y·width in that photo
};

// The input of the photo-collection solver: photos, 3D points and which photos see each point,
// and the photos to decompose. Every photo takes part in the reflectance-ratio estimation (the
// paper's Nr images); the `decomposed` ones (Nd) get layers.
struct PhotoCollection {
  std::vector<CollectionPhoto> photos;
  std::vector<Eigen::Vector3f> points;  // world positions
  // observations[i]: the photos that see point i and the pixel there, ascending by photo.
  std::vector<std::vector<PointObservation>> observations;
  std::vector<int> decomposed;  // ascending photo indices

  std::size_t point_count() const { return points.size(); }
  // Throws InvalidArgument naming the bad photo, point or index.
  void validate() const;
};

// Builds a collection from photos, points and, per point, the indices of the photos that see it
// (as the reconstruction says). A listed photo is kept as an observation only where the point
// projects in front of the camera and inside the image; its pixel is the nearest one. Throws
// InvalidArgument for a photo index out of range, a photo whose radiance is not 3-channel at
// its camera's size, or an empty or out-of-range `decomposed`.
PhotoCollection make_photo_collection(std::vector<CollectionPhoto> photos, std::vector<Eigen::Vector3f> points,
                                      const std::vector<std::vector<int>>& visibility, std::vector<int> decomposed);

// The indices of the decomposed photos by position: inverse[photo] = k when decomposed[k] == photo,
// else -1.
std::vector<int> decomposed_slots(const PhotoCollection& collection);

}  // namespace intrinsic::collection
