#pragma once

#include <Eigen/Geometry>

namespace intrinsic {

// A rigid transform. Variables are named by direction, `world_from_camera` maps camera
// coordinates to world coordinates (a camera-to-world pose).
using Rigid3f = Eigen::Isometry3f;
using Rigid3d = Eigen::Isometry3d;

// A pose as a TUM trajectory line stores it: translation and unit quaternion (qx qy qz qw).
struct TumPose {
  double timestamp = 0.0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

Rigid3d to_rigid(const TumPose& pose);
// Quaternion normalised with qw >= 0.
TumPose to_tum(double timestamp, const Rigid3d& world_from_camera);

// Linear interpolation of the translation and spherical interpolation of the rotation;
// t = 0 gives `a`, t = 1 gives `b`.
Rigid3d interpolate(const Rigid3d& a, const Rigid3d& b, double t);

// Rotation angle of `delta` in radians and its translation length.
double rotation_angle(const Rigid3d& delta);
double translation_norm(const Rigid3d& delta);

// The rigid transform whose rotation is exp([omega]x) and translation `translation`.
Rigid3d rigid_from_rotation_vector(const Eigen::Vector3d& omega, const Eigen::Vector3d& translation);

}  // namespace intrinsic
