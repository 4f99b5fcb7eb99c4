#include "intrinsic/synth/presets.hpp"

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {

Rigid3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll) {
  const Eigen::Vector3d forward = target - eye;
  require(forward.norm() > 0.0, "look_at: eye and target coincide");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  require(z.cross(up).norm() > 1e-9, "look_at: the viewing direction is vertical");
  // Camera x right, y down, z forward: x = z × up, y = z × x.
  const Eigen::Vector3d x0 = z.cross(up).normalized();
  const Eigen::Vector3d y0 = z.cross(x0);
  const double c = std::cos(roll), s = std::sin(roll);
  Rigid3d out = Rigid3d::Identity();
  out.linear().col(0) = c * x0 + s * y0;
  out.linear().col(1) = -s * x0 + c * y0;
  out.linear().col(2) = z;
  out.translation() = eye;
  return out;
}

namespace {

// Square pixels, principal point at the image centre, focal length in proportion to the width.
PinholeCamera centred_camera(int width, int height, float focal_at_640) {
  require(width > 0 && height > 0, "camera: width and height must be positive");
  const float f = focal_at_640 * static_cast<float>(width) / 640.0f;
  return PinholeCamera{width, height, f, f, 0.5f * static_cast<float>(width - 1), 0.5f * static_cast<float>(height - 1)};
}

}  // namespace

PinholeCamera room_camera(int width, int height) { return centred_camera(width, height, 525.0f); }

PinholeCamera facade_camera(int width, int height) { return centred_camera(width, height, 760.0f); }

}  // namespace intrinsic::synth
