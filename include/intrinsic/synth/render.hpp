#pragma once

#include <Eigen/Core>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/synth/lighting.hpp"
#include "intrinsic/synth/scene.hpp"
#include "intrinsic/synth/shader.hpp"

namespace intrinsic::synth {

// The ray through pixel (u, v) (centre-of-pixel convention of PinholeCamera), in world
// coordinates, computed in double precision and rounded once.
Ray camera_ray(const PinholeCamera& camera, const Rigid3d& world_from_camera, const Eigen::Vector2d& pixel);

// Everything the renderer knows about one camera ray.
struct SurfaceSample {
  bool hit = false;
  float depth = 0.0f;     // z along the optical axis, metres; 0 when nothing is hit
  float distance = 0.0f;  // along the ray
  Eigen::Vector3f point = Eigen::Vector3f::Zero();   // world
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // world, facing the camera
  Eigen::Vector3f albedo = Eigen::Vector3f::Zero();
  Eigen::Vector3f shading = Eigen::Vector3f::Zero();
  Eigen::Vector3f radiance = Eigen::Vector3f::Zero();  // albedo ⊙ shading, or the sky background
  int object = -1;
  int material = -1;
};

// The sample at a sub-pixel position; what render() computes at each pixel centre.
SurfaceSample sample_pixel(const Shader& shader, const PinholeCamera& camera, const Rigid3d& world_from_camera,
                           const Eigen::Vector2d& pixel);

// One frame and its exact ground truth, one ray per pixel centre (no anti-aliasing, so every
// layer describes the same surface point and image = albedo ⊙ shading holds per pixel up to one
// float rounding). Pixels whose ray misses the scene have image = the sky background and zero in
// every other layer.
struct RenderedFrame {
  ImageF image;          // linear RGB radiance
  ImageF albedo;         // linear RGB
  ImageF shading;        // RGB; exactly grey under white lights (Lighting::is_white)
  ImageF depth;          // 1 channel: z along the optical axis, metres, 0 = no surface
  ImageF normals;        // 3 channels: unit normal in the camera frame, facing the camera; 0 = none
  ImageU16 object_id;    // object index + 1, 0 = none
  ImageU16 material_id;  // material index + 1, 0 = none
};

// Renders on core's parallel_for; the result is bit-identical for any thread count.
// Throws InvalidArgument for an invalid camera or lighting.
RenderedFrame render(const Scene& scene, const Lighting& lighting, const PinholeCamera& camera,
                     const Rigid3d& world_from_camera);

}  // namespace intrinsic::synth
