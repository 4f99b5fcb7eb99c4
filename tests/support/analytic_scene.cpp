#include "support/analytic_scene.hpp"

#include <cmath>
#include <limits>

namespace intrinsic::test {

AnalyticScene& AnalyticScene::add_plane(const Eigen::Vector3f& normal, float offset) {
  const float norm = normal.norm();
  planes_.push_back({normal / norm, offset / norm});
  return *this;
}

AnalyticScene& AnalyticScene::add_sphere(const Eigen::Vector3f& centre, float radius) {
  spheres_.push_back({centre, radius});
  return *this;
}

std::optional<AnalyticScene::Hit> AnalyticScene::intersect(const Eigen::Vector3f& origin,
                                                           const Eigen::Vector3f& direction) const {
  // Double precision, so that the reference is far more exact than what it checks.
  const Eigen::Vector3d o = origin.cast<double>(), d = direction.cast<double>();
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (const Plane& p : planes_) {
    const Eigen::Vector3d n = p.normal.cast<double>();
    const double denominator = n.dot(d);
    if (std::abs(denominator) < 1e-12) continue;
    const double t = (p.offset - n.dot(o)) / denominator;
    if (t > 1e-9 && t < best) {
      best = t;
      normal = denominator < 0.0 ? n : Eigen::Vector3d(-n);
    }
  }
  for (const Sphere& s : spheres_) {
    const Eigen::Vector3d oc = o - s.centre.cast<double>();
    const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - double{s.radius} * s.radius;
    const double discriminant = b * b - a * c;
    if (discriminant < 0.0) continue;
    const double root = std::sqrt(discriminant);
    for (const double t : {(-b - root) / a, (-b + root) / a}) {
      if (t > 1e-9 && t < best) {
        best = t;
        Eigen::Vector3d n = (oc + t * d).normalized();
        if (n.dot(d) > 0.0) n = -n;
        normal = n;
      }
      if (t > 1e-9) break;
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  return Hit{static_cast<float>(best), normal.cast<float>()};
}

ImageF AnalyticScene::render_depth(const PinholeCamera& camera, const Rigid3f& world_from_camera) const {
  ImageF depth, vertices, normals;
  render_maps(camera, world_from_camera, depth, vertices, normals);
  return depth;
}

void AnalyticScene::render_maps(const PinholeCamera& camera, const Rigid3f& world_from_camera, ImageF& depth,
                                ImageF& vertices, ImageF& normals) const {
  depth = ImageF(camera.width, camera.height, 1);
  vertices = ImageF(camera.width, camera.height, 3);
  normals = ImageF(camera.width, camera.height, 3);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      // A unit-z camera ray: its parameter at the hit is the camera z.
      const Eigen::Vector3f direction = world_from_camera.linear() * camera.ray(static_cast<float>(x), static_cast<float>(y));
      const auto hit = intersect(world_from_camera.translation(), direction);
      if (!hit) continue;
      depth(x, y) = hit->t;
      Eigen::Map<Eigen::Vector3f>(vertices.pixel(x, y)) = world_from_camera.translation() + hit->t * direction;
      Eigen::Map<Eigen::Vector3f>(normals.pixel(x, y)) = hit->normal;
    }
}

std::optional<float> AnalyticScene::projective_distance(const Rigid3f& world_from_camera,
                                                        const Eigen::Vector3f& point) const {
  const Eigen::Vector3f in_camera = world_from_camera.inverse() * point;
  if (in_camera.z() <= 0.0f) return std::nullopt;
  const Eigen::Vector3f direction = world_from_camera.linear() * (in_camera / in_camera.z());
  const auto hit = intersect(world_from_camera.translation(), direction);
  if (!hit) return std::nullopt;
  return hit->t - in_camera.z();
}

float AnalyticScene::distance(const Eigen::Vector3f& point) const {
  float best = std::numeric_limits<float>::infinity();
  for (const Plane& p : planes_) best = std::min(best, std::abs(p.normal.dot(point) - p.offset));
  for (const Sphere& s : spheres_) best = std::min(best, std::abs((point - s.centre).norm() - s.radius));
  return best;
}

Rigid3f look_at(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up) {
  const Eigen::Vector3f z = (target - eye).normalized();
  const Eigen::Vector3f y = -(up - up.dot(z) * z).normalized();
  const Eigen::Vector3f x = y.cross(z);
  Rigid3f pose = Rigid3f::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}

PinholeCamera vga_camera() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 525.0f;
  camera.cx = 319.5f;
  camera.cy = 239.5f;
  return camera;
}

PinholeCamera small_camera() { return vga_camera().downsampled(); }

}  // namespace intrinsic::test
