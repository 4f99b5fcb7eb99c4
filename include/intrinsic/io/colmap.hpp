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

// COLMAP's projection: normalised coordinates (u, v) = (x/z, y/z), distortion (du, dv) added,
// then pixel = (fx (u + du) + cx, fy (v + dv) + cy) with fx = fy = f for the SIMPLE_ models and
// r^2 = u^2 + v^2:
//   SIMPLE_RADIAL  du = u k r^2,                                   dv = v k r^2
//   RADIAL         du = u (k1 r^2 + k2 r^4),                       dv = v (k1 r^2 + k2 r^4)
//   OPENCV         du = u (k1 r^2 + k2 r^4) + 2 p1 u v + p2 (r^2 + 2 u^2),
//                  dv = v (k1 r^2 + k2 r^4) + 2 p2 u v + p1 (r^2 + 2 v^2)
struct ColmapCamera {
  std::uint32_t id = 0;
  ColmapCameraModel model = ColmapCameraModel::kPinhole;
  int width = 0;
  int height = 0;
  std::vector<double> params;  // colmap_parameter_count(model) values, in the order above

  // Pixel (COLMAP convention) of a point in camera coordinates (z > 0 assumed), distortion
  // applied.
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_camera) const;
  // The ray (z = 1) through a pixel (COLMAP convention), distortion removed by Newton's method
  // (exact to ~1e-12 where the distortion is invertible, i.e. inside the image for real lenses).
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;
  bool has_distortion() const;  // a distortion parameter is non-zero
  // The same camera without distortion, in this library's pixel convention.
  PinholeCamera pinhole() const;
  // A PINHOLE camera in COLMAP's pixel convention from one in this library's (pinhole()'s inverse).
  static ColmapCamera from_pinhole(std::uint32_t id, const PinholeCamera& camera);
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
  // The ids of `images` in the order of the images file's records, as read. Empty for a model
  // built in memory, which then counts as ordered by id.
  std::vector<std::uint32_t> image_file_order;

  const ColmapImage* find_image(const std::string& name) const;
  // image_file_order when it is set, else the image ids in ascending order: the order
  // write_colmap_text writes the images in, and the order COLMAP's dense fusion numbers the
  // images of its workspace by (see ColmapDensePoints::visibility).
  std::vector<std::uint32_t> ordered_image_ids() const;
  // Throws ParseError(source, ...) when a camera has the wrong parameter count or a size <= 0,
  // an image names an unknown camera, a 2D point names an unknown 3D point, a track names an
  // unknown image, a 2D point index out of range or a 2D point that names another 3D point,
  // a 2D point is missing from its 3D point's track, or image_file_order is set but does not
  // list every image exactly once.
  void check_consistency(const std::string& source) const;
};

// Reads cameras, images and points3D from `folder`, text (.txt) or binary (.bin), whichever is
// present (binary preferred when all three .bin files are), and checks consistency. Camera
// models other than the five above are rejected. Errors: IoError when the files are missing
// or unreadable; ParseError naming "file:line" (text) or the file and record number (binary)
// for malformed records, duplicate ids, wrong counts, truncated files and the consistency
// failures of check_consistency.
ColmapModel read_colmap_model(const std::filesystem::path& folder);
// Writes the text format (cameras.txt, images.txt, points3D.txt; numbers in their shortest
// exact decimal form, quaternions with qw >= 0), each file atomically. InvalidArgument when
// the model fails check_consistency.
void write_colmap_text(const std::filesystem::path& folder, const ColmapModel& model);

// COLMAP's dense fused point cloud: fused.ply (x y z nx ny nz red green blue) and, when
// present beside it, fused.ply.vis (uint64 point count, then per point a uint32 count and that
// many uint32 image indices, little-endian).
struct ColmapDensePoints {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;                    // empty when the PLY has none
  std::vector<Eigen::Matrix<std::uint8_t, 3, 1>> colors;  // empty when the PLY has none
  // visibility[i]: the images whose depth maps were fused into point i. The values are not
  // image ids but 0-based indices into the registered images of the dense workspace's sparse
  // model (dense/N/sparse, the undistorted one) in the order COLMAP loaded it, which is the
  // order of the records of its images.bin / images.txt: the image id is
  // read_colmap_model(workspace / "sparse").ordered_image_ids()[index].
  // Empty when there is no .vis file.
  std::vector<std::vector<std::uint32_t>> visibility;
};
// Reads fused.ply with read_ply. IoError / ParseError naming the file for a missing or
// malformed fused.ply or .vis file (errors in the .vis name the point), or a .vis file whose
// point count differs from the PLY's.
ColmapDensePoints read_colmap_fused(const std::filesystem::path& fused_ply);

}  // namespace intrinsic::io
