#include "intrinsic/synth/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

// Turns an outward normal to face the ray's origin.
Vector3f facing(const Vector3f& normal, const Ray& ray) {
  return normal.dot(ray.direction) > 0.0f ? Vector3f(-normal) : normal;
}

bool in_range(float t, float t_min, float t_max) { return t > t_min && t < t_max; }

std::optional<ShapeHit> intersect_plane(const Plane& plane, const Ray& ray, float t_min, float t_max) {
  const Vector3f n = plane.normal();
  const float denom = n.dot(ray.direction);
  if (std::abs(denom) < 1e-12f) return std::nullopt;
  const float t = n.dot(plane.origin - ray.origin) / denom;
  if (!in_range(t, t_min, t_max)) return std::nullopt;
  const Vector3f local = ray.at(t) - plane.origin;
  const float a = local.dot(plane.u_axis);
  const float b = local.dot(plane.v_axis);
  ShapeHit hit;
  if (plane.bounded()) {
    if (std::abs(a) > plane.half_extent.x() || std::abs(b) > plane.half_extent.y()) return std::nullopt;
    hit.uv = Vector2f(a + plane.half_extent.x(), b + plane.half_extent.y());
  } else {
    hit.uv = Vector2f(a, b);
  }
  hit.t = t;
  hit.normal = denom < 0.0f ? n : Vector3f(-n);
  return hit;
}

// The two axes other than `axis`, in increasing order.
std::pair<int, int> other_axes(int axis) {
  return axis == 0 ? std::pair{1, 2} : axis == 1 ? std::pair{0, 2} : std::pair{0, 1};
}

std::optional<ShapeHit> intersect_box(const Box& box, const Ray& ray, float t_min, float t_max) {
  const Eigen::Matrix3f box_from_world = box.world_from_box.linear().transpose();
  const Vector3f o = box_from_world * (ray.origin - box.world_from_box.translation());
  const Vector3f d = box_from_world * ray.direction;
  const Vector3f& h = box.half_size;
  float t_enter = -kInfinity, t_exit = kInfinity;
  int enter_axis = -1, exit_axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0f) {
      if (std::abs(o[i]) > h[i]) return std::nullopt;
      continue;
    }
    const float t0 = (-h[i] - o[i]) / d[i];
    const float t1 = (h[i] - o[i]) / d[i];
    const float near = std::min(t0, t1), far = std::max(t0, t1);
    if (near > t_enter) {
      t_enter = near;
      enter_axis = i;
    }
    if (far < t_exit) {
      t_exit = far;
      exit_axis = i;
    }
  }
  if (t_enter > t_exit) return std::nullopt;
  // From outside the nearer face is the entry; from inside it is the exit. Either way the face
  // seen has its normal against the ray: -sign(d) along that axis.
  const bool outside = in_range(t_enter, t_min, t_max);
  const float t = outside ? t_enter : t_exit;
  const int axis = outside ? enter_axis : exit_axis;
  if (axis < 0 || !in_range(t, t_min, t_max)) return std::nullopt;
  Vector3f normal_local = Vector3f::Zero();
  normal_local[axis] = d[axis] > 0.0f ? -1.0f : 1.0f;
  const Vector3f p = o + t * d;
  const auto [b, c] = other_axes(axis);
  ShapeHit hit;
  hit.t = t;
  hit.normal = box.world_from_box.linear() * normal_local;
  hit.uv = Vector2f(p[b] + h[b], p[c] + h[c]);
  return hit;
}

std::optional<ShapeHit> intersect_sphere(const Sphere& sphere, const Ray& ray, float t_min, float t_max) {
  // The distance of closest approach is computed directly rather than through b^2 - c, which
  // loses most of float's digits when the sphere is far away (Haines et al., Ray Tracing Gems,
  // ch. 7).
  const Vector3f oc = ray.origin - sphere.centre;
  const float b = oc.dot(ray.direction);
  const Vector3f closest = oc - b * ray.direction;
  const float disc = sphere.radius * sphere.radius - closest.squaredNorm();
  if (disc < 0.0f) return std::nullopt;
  const float s = std::sqrt(disc);
  float t = -b - s;
  if (!in_range(t, t_min, t_max)) t = -b + s;
  if (!in_range(t, t_min, t_max)) return std::nullopt;
  const Vector3f local = ray.at(t) - sphere.centre;
  ShapeHit hit;
  hit.t = t;
  hit.normal = facing(local / sphere.radius, ray);
  hit.uv = Vector2f(sphere.radius * std::atan2(local.y(), local.x()),
                    sphere.radius * std::acos(std::clamp(local.z() / sphere.radius, -1.0f, 1.0f)));
  return hit;
}

std::optional<ShapeHit> intersect_cylinder(const Cylinder& cylinder, const Ray& ray, float t_min, float t_max) {
  const Eigen::Matrix3f local_from_world = cylinder.world_from_cylinder.linear().transpose();
  const Vector3f o = local_from_world * (ray.origin - cylinder.world_from_cylinder.translation());
  const Vector3f d = local_from_world * ray.direction;
  const float r = cylinder.radius, h = cylinder.half_height;
  float best = t_max;
  Vector3f best_normal = Vector3f::Zero();
  bool side = false;
  const float a = d.x() * d.x() + d.y() * d.y();
  if (a > 0.0f) {
    // Closest approach to the axis in the xy plane, as for the sphere.
    const float tc = -(o.x() * d.x() + o.y() * d.y()) / a;
    const Vector2f q(o.x() + tc * d.x(), o.y() + tc * d.y());
    const float disc = r * r - q.squaredNorm();
    if (disc >= 0.0f) {
      const float dt = std::sqrt(disc / a);
      for (const float t : {tc - dt, tc + dt}) {
        if (t > t_min && t < best && std::abs(o.z() + t * d.z()) <= h) {
          best = t;
          best_normal = Vector3f(o.x() + t * d.x(), o.y() + t * d.y(), 0.0f) / r;
          side = true;
          break;
        }
      }
    }
  }
  if (d.z() != 0.0f) {
    for (const float cap : {-h, h}) {
      const float t = (cap - o.z()) / d.z();
      const Vector2f p(o.x() + t * d.x(), o.y() + t * d.y());
      if (t > t_min && t < best && p.squaredNorm() <= r * r) {
        best = t;
        best_normal = Vector3f(0.0f, 0.0f, cap > 0.0f ? 1.0f : -1.0f);
        side = false;
      }
    }
  }
  if (!(best < t_max)) return std::nullopt;
  const Vector3f p = o + best * d;
  ShapeHit hit;
  hit.t = best;
  hit.normal = facing(cylinder.world_from_cylinder.linear() * best_normal, ray);
  hit.uv = side ? Vector2f(r * std::atan2(p.y(), p.x()), p.z() + h) : Vector2f(p.x(), p.y());
  return hit;
}

Aabb transformed_box_bounds(const Eigen::Isometry3f& world_from_local, const Vector3f& half) {
  Aabb out;
  for (int corner = 0; corner < 8; ++corner) {
    const Vector3f local((corner & 1) ? half.x() : -half.x(), (corner & 2) ? half.y() : -half.y(),
                         (corner & 4) ? half.z() : -half.z());
    out.extend(world_from_local * local);
  }
  return out;
}

bool is_unit(const Vector3f& v) { return std::abs(v.norm() - 1.0f) < 1e-4f; }
bool is_rotation(const Eigen::Matrix3f& r) {
  return (r.transpose() * r - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff() < 1e-4f &&
         r.determinant() > 0.0f;
}

void check(bool ok, const std::string& field) {
  if (!ok) throw InvalidArgument("synth shape: " + field + " is invalid");
}

}  // namespace

std::optional<ShapeHit> intersect(const Shape& shape, const Ray& ray, float t_min, float t_max) {
  return std::visit(
      [&](const auto& s) -> std::optional<ShapeHit> {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Plane>) return intersect_plane(s, ray, t_min, t_max);
        else if constexpr (std::is_same_v<S, Box>) return intersect_box(s, ray, t_min, t_max);
        else if constexpr (std::is_same_v<S, Sphere>) return intersect_sphere(s, ray, t_min, t_max);
        else return intersect_cylinder(s, ray, t_min, t_max);
      },
      shape);
}

Aabb bounds(const Shape& shape) {
  // Padded so that flat shapes (rectangles in an axis plane) still have a volume the slab test
  // can hit robustly.
  constexpr float kPad = 1e-4f;
  Aabb out = std::visit(
      [](const auto& s) -> Aabb {
        using S = std::decay_t<decltype(s)>;
        Aabb b;
        if constexpr (std::is_same_v<S, Plane>) {
          if (!s.bounded()) return Aabb{Vector3f::Constant(-kInfinity), Vector3f::Constant(kInfinity)};
          for (const float su : {-1.0f, 1.0f})
            for (const float sv : {-1.0f, 1.0f})
              b.extend(s.origin + su * s.half_extent.x() * s.u_axis + sv * s.half_extent.y() * s.v_axis);
        } else if constexpr (std::is_same_v<S, Box>) {
          b = transformed_box_bounds(s.world_from_box, s.half_size);
        } else if constexpr (std::is_same_v<S, Sphere>) {
          b.extend(s.centre - Vector3f::Constant(s.radius));
          b.extend(s.centre + Vector3f::Constant(s.radius));
        } else {
          b = transformed_box_bounds(s.world_from_cylinder, Vector3f(s.radius, s.radius, s.half_height));
        }
        return b;
      },
      shape);
  out.min -= Vector3f::Constant(kPad);
  out.max += Vector3f::Constant(kPad);
  return out;
}

void validate(const Shape& shape) {
  std::visit(
      [](const auto& s) {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Plane>) {
          check(is_unit(s.u_axis), "Plane.u_axis (must be unit length)");
          check(is_unit(s.v_axis), "Plane.v_axis (must be unit length)");
          check(std::abs(s.u_axis.dot(s.v_axis)) < 1e-4f, "Plane.v_axis (must be orthogonal to u_axis)");
          check(s.half_extent.x() > 0.0f && s.half_extent.y() > 0.0f, "Plane.half_extent");
          check(s.origin.allFinite(), "Plane.origin");
        } else if constexpr (std::is_same_v<S, Box>) {
          check((s.half_size.array() > 0.0f).all() && s.half_size.allFinite(), "Box.half_size");
          check(is_rotation(s.world_from_box.linear()), "Box.world_from_box (rotation not orthonormal)");
        } else if constexpr (std::is_same_v<S, Sphere>) {
          check(s.radius > 0.0f && std::isfinite(s.radius), "Sphere.radius");
          check(s.centre.allFinite(), "Sphere.centre");
        } else {
          check(s.radius > 0.0f && std::isfinite(s.radius), "Cylinder.radius");
          check(s.half_height > 0.0f && std::isfinite(s.half_height), "Cylinder.half_height");
          check(is_rotation(s.world_from_cylinder.linear()), "Cylinder.world_from_cylinder (rotation not orthonormal)");
        }
      },
      shape);
}

Plane make_rectangle(const Vector3f& centre, const Vector3f& u_direction, const Vector3f& v_direction,
                     float u_length, float v_length) {
  Plane plane;
  plane.origin = centre;
  plane.u_axis = u_direction.normalized();
  plane.v_axis = v_direction.normalized();
  plane.half_extent = Vector2f(0.5f * u_length, 0.5f * v_length);
  return plane;
}

Box make_box(const Vector3f& centre, const Vector3f& size, float yaw) {
  Box box;
  box.world_from_box = Eigen::Translation3f(centre) * Eigen::AngleAxisf(yaw, Vector3f::UnitZ());
  box.half_size = 0.5f * size;
  return box;
}

Cylinder make_cylinder(const Vector3f& base, const Vector3f& axis, float radius, float height) {
  const Vector3f unit_axis = axis.normalized();
  Cylinder cylinder;
  cylinder.world_from_cylinder = Eigen::Translation3f(base + 0.5f * height * unit_axis) *
                                 Eigen::Quaternionf::FromTwoVectors(Vector3f::UnitZ(), unit_axis);
  cylinder.radius = radius;
  cylinder.half_height = 0.5f * height;
  return cylinder;
}

}  // namespace intrinsic::synth
