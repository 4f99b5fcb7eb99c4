#pragma once

#include <Eigen/Core>

namespace intrinsic {

// A pinhole camera without distortion. Camera frame: x right, y down, z forward. Pixel (u, v)
// has its centre at integer coordinates, so the image centre is ((width-1)/2, (height-1)/2).
struct PinholeCamera {
  int width = 0;
  int height = 0;
  float fx = 0.0f;
  float fy = 0.0f;
  float cx = 0.0f;
  float cy = 0.0f;

  // Pixel of a point in camera coordinates (z > 0 assumed).
  Eigen::Vector2f project(const Eigen::Vector3f& point_in_camera) const {
    return {fx * point_in_camera.x() / point_in_camera.z() + cx,
            fy * point_in_camera.y() / point_in_camera.z() + cy};
  }
  // The camera-frame point at pixel (u, v) whose z equals `depth`.
  Eigen::Vector3f unproject(float u, float v, float depth) const {
    return {(u - cx) / fx * depth, (v - cy) / fy * depth, depth};
  }
  Eigen::Vector3f unproject(const Eigen::Vector2f& pixel, float depth) const {
    return unproject(pixel.x(), pixel.y(), depth);
  }
  // Unit-z ray direction through pixel (u, v).
  Eigen::Vector3f ray(float u, float v) const { return unproject(u, v, 1.0f); }

  bool contains(const Eigen::Vector2f& pixel) const {
    return pixel.x() > -0.5f && pixel.y() > -0.5f && pixel.x() < width - 0.5f &&
           pixel.y() < height - 0.5f;
  }

  Eigen::Matrix3f matrix() const;

  // The camera of an image resampled to `new_width` x `new_height` covering the same field of
  // view (pixel-centre convention kept: a pyramid level halves the pixel grid).
  PinholeCamera resized(int new_width, int new_height) const;
  // The camera of the next coarser pyramid level (half size, rounded down).
  PinholeCamera downsampled() const { return resized(width / 2, height / 2); }

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

}  // namespace intrinsic
