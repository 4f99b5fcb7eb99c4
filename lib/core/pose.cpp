#include "intrinsic/core/pose.hpp"

#include <algorithm>
#include <cmath>

namespace intrinsic {

Rigid3d to_rigid(const TumPose& pose) {
  Rigid3d out = Rigid3d::Identity();
  out.linear() = pose.rotation.normalized().toRotationMatrix();
  out.translation() = pose.translation;
  return out;
}

TumPose to_tum(double timestamp, const Rigid3d& world_from_camera) {
  TumPose out;
  out.timestamp = timestamp;
  out.translation = world_from_camera.translation();
  Eigen::Quaterniond q(world_from_camera.rotation());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() *= -1.0;
  out.rotation = q;
  return out;
}

Rigid3d interpolate(const Rigid3d& a, const Rigid3d& b, double t) {
  const Eigen::Quaterniond qa(a.rotation());
  const Eigen::Quaterniond qb(b.rotation());
  Rigid3d out = Rigid3d::Identity();
  out.linear() = qa.slerp(t, qb).toRotationMatrix();
  out.translation() = (1.0 - t) * a.translation() + t * b.translation();
  return out;
}

double rotation_angle(const Rigid3d& delta) {
  const double c = (delta.rotation().trace() - 1.0) * 0.5;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

double translation_norm(const Rigid3d& delta) { return delta.translation().norm(); }

Rigid3d rigid_from_rotation_vector(const Eigen::Vector3d& omega, const Eigen::Vector3d& translation) {
  Rigid3d out = Rigid3d::Identity();
  const double angle = omega.norm();
  if (angle > 0.0) out.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
  out.translation() = translation;
  return out;
}

}  // namespace intrinsic
