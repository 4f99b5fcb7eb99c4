#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/pose.hpp"

namespace intrinsic::io {

// COLMAP's image coordinates put the centre of the top-left pixel at (0.5, 0.5); this library
// puts it at (0, 0). library_pixel = colmap_pixel - kColmapPixelOffset.
inline constexpr double kColmapPixelOffset = 0.5;

// The camera models this reader supports, with COLMAP's model ids and parameter order:
//   SIMPLE_PINHOLE (0): f, cx, cy
//   PINHOLE        (1): fx, fy, cx, cy
//   SIMPLE_RADIAL  (2): f, cx, cy, k
//   RADIAL         (3): f, cx, cy, k1, k2
//   OPENCV         (4): fx, fy, cx, cy, k1, k2, p1, p2
enum class ColmapCameraModel { kSimplePinhole = 0, kPinhole = 1, kSimpleRadial = 2, kRadial = 3, kOpenCV = 4 };

std::string to_string(ColmapCameraModel model);                          // "PINHOLE", ...
std::optional<ColmapCameraModel> parse_colmap_camera_model(const std::string& name);
int colmap_parameter_count(ColmapCameraModel model);

struct ColmapCamera {
  std::uint32_t id = 0;
  ColmapCameraModel model = ColmapCameraModel::kPinhole;
  int width = 0;
  int height = 0;
  std::vector<double> params;

  // Pixel (COLMAP convention) of a point in camera coordinates (z > 0), distortion applied.
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_camera) const;
  // The ray (z = 1) through a pixel (COLMAP convention), distortion removed iteratively.
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;
  bool has_distortion() const;
  // The same camera without distortion, in this library's pixel convention.
  PinholeCamera pinhole() const;
};

struct ColmapPoint2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // COLMAP pixel convention
  std::int64_t point3d_id = -1;                  // -1: not triangulated
};

struct ColmapImage {
  std::uint32_t id = 0;
  std::string name;  // relative to the image folder
  std::uint32_t camera_id = 0;
  Rigid3d camera_from_world = Rigid3d::Identity();
  std::vector<ColmapPoint2D> points2d;

  Rigid3d world_from_camera() const { return camera_from_world.inverse(); }
};

struct ColmapTrackElement {
  std::uint32_t image_id = 0;
  std::uint32_t point2d_index = 0;
};

struct ColmapPoint3D {
  std::uint64_t id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<std::uint8_t, 3, 1> color = Eigen::Matrix<std::uint8_t, 3, 1>::Zero();
  double error = 0.0;
  std::vector<ColmapTrackElement> track;
};

struct ColmapModel {
  std::map<std::uint32_t, ColmapCamera> cameras;
  std::map<std::uint32_t, ColmapImage> images;
  std::map<std::uint64_t, ColmapPoint3D> points;

  const ColmapImage* find_image(const std::string& name) const;
  // Throws ParseError(source, ...) when an image names an unknown camera, a 2D point names an
  // unknown 3D point, a track names an unknown image or a 2D point index out of range, or a
  // camera has the wrong parameter count.
  void check_consistency(const std::string& source) const;
};

// Reads cameras, images and points3D from `folder`, text (.txt) or binary (.bin), whichever is
// present (binary preferred when both are). Errors name "file:line" (text) or the file and
// record (binary).
ColmapModel read_colmap_model(const std::filesystem::path& folder);
// Writes the text format (cameras.txt, images.txt, points3D.txt), each file atomically.
void write_colmap_text(const std::filesystem::path& folder, const ColmapModel& model);

// COLMAP's dense fused point cloud: fused.ply (x y z nx ny nz red green blue) and, when
// present, fused.ply.vis (for each point, the indices of the images that see it, exactly as
// COLMAP writes them; see read_colmap_fused's documentation in the source for what they index).
struct ColmapDensePoints {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Matrix<std::uint8_t, 3, 1>> colors;
  std::vector<std::vector<std::uint32_t>> visibility;  // empty when there is no .vis file
};
ColmapDensePoints read_colmap_fused(const std::filesystem::path& fused_ply);

}  // namespace intrinsic::io
