#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"

namespace intrinsic::test {

// Planes and spheres with exact ray intersections: depth maps, vertex and normal maps, and
// distances, for tests that need ground truth geometry.
class AnalyticScene {
 public:
  struct Hit {
    float t = 0.0f;                                    // ray parameter
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit, facing the ray's origin
  };

  // The plane {x : normal . x = offset} (normal normalised here).
  AnalyticScene& add_plane(const Eigen::Vector3f& normal, float offset);
  AnalyticScene& add_sphere(const Eigen::Vector3f& centre, float radius);

  // Nearest hit with t > 0 along origin + t * direction.
  std::optional<Hit> intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) const;

  // Camera z of the nearest surface through each pixel centre (0 where the ray hits nothing).
  ImageF render_depth(const PinholeCamera& camera, const Rigid3f& world_from_camera) const;
  // World-frame vertices and normals (facing the camera); depth 0 where nothing is hit.
  void render_maps(const PinholeCamera& camera, const Rigid3f& world_from_camera, ImageF& depth,
                   ImageF& vertices, ImageF& normals) const;

  // The projective signed distance of a point seen from a camera centre: the distance along the
  // viewing ray from the point to the first surface beyond the camera, measured in camera z
  // (surface z minus point z), or nullopt when the ray hits nothing.
  std::optional<float> projective_distance(const Rigid3f& world_from_camera, const Eigen::Vector3f& point) const;

  // Unsigned Euclidean distance to the nearest surface.
  float distance(const Eigen::Vector3f& point) const;

 private:
  struct Plane {
    Eigen::Vector3f normal;
    float offset;
  };
  struct Sphere {
    Eigen::Vector3f centre;
    float radius;
  };
  std::vector<Plane> planes_;
  std::vector<Sphere> spheres_;
};

// A camera at `eye` looking at `target`, image y pointing along -up.
Rigid3f look_at(const Eigen::Vector3f& eye, const Eigen::Vector3f& target,
                const Eigen::Vector3f& up = Eigen::Vector3f::UnitZ());

// A Kinect-like 640x480 camera (fx = fy = 525), and the same at half size (320x240).
PinholeCamera vga_camera();
PinholeCamera small_camera();

}  // namespace intrinsic::test
