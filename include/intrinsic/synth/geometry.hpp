#pragma once

#include <cmath>
#include <limits>
#include <optional>
#include <variant>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace intrinsic::synth {

inline constexpr float kInfinity = std::numeric_limits<float>::infinity();

// A ray origin + t * direction; `direction` is unit length, so t is the distance in metres.
struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();

  Eigen::Vector3f at(float t) const { return origin + t * direction; }
};

// Where a ray meets one primitive.
struct ShapeHit {
  float t = kInfinity;
  // World-frame unit normal, turned to face the ray's origin (so two-sided planes and hits from
  // inside a solid shade the side that is seen).
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  // Surface coordinates in metres, the domain of the procedural albedo (see each primitive).
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
};

// An axis-aligned bounding box; empty when min > max.
struct Aabb {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(kInfinity);
  Eigen::Vector3f max = Eigen::Vector3f::Constant(-kInfinity);

  void extend(const Eigen::Vector3f& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Aabb& other) {
    min = min.cwiseMin(other.min);
    max = max.cwiseMax(other.max);
  }
  bool is_finite() const { return min.allFinite() && max.allFinite(); }
  Eigen::Vector3f centre() const { return 0.5f * (min + max); }
};

// A plane through `origin` spanned by the orthonormal `u_axis`, `v_axis`; its normal is
// u_axis × v_axis. Bounded to |u| <= half_extent.x(), |v| <= half_extent.y() around `origin`
// (infinite extents: an unbounded plane). Two-sided. uv = the offsets along the axes from the
// rectangle's corner origin - half_extent (from `origin` itself when unbounded).
struct Plane {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f u_axis = Eigen::Vector3f::UnitX();
  Eigen::Vector3f v_axis = Eigen::Vector3f::UnitY();
  Eigen::Vector2f half_extent = Eigen::Vector2f::Constant(kInfinity);

  Eigen::Vector3f normal() const { return u_axis.cross(v_axis); }
  bool bounded() const { return std::isfinite(half_extent.x()) && std::isfinite(half_extent.y()); }
};

// A box of half sizes `half_size` centred at world_from_box's origin, oriented by its rotation.
// uv on a face normal to box axis k: the other two box coordinates measured from the face's
// corner, in axis order (x, y, z), e.g. a face normal to x has uv = (y + hy, z + hz).
struct Box {
  Eigen::Isometry3f world_from_box = Eigen::Isometry3f::Identity();
  Eigen::Vector3f half_size = Eigen::Vector3f::Constant(0.5f);
};

// uv = (radius * longitude, radius * colatitude), longitude atan2(y, x) in (-pi, pi] and
// colatitude measured from +z, both about the centre.
struct Sphere {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  float radius = 1.0f;
};

// A closed (capped) cylinder around world_from_cylinder's z axis, centred at its origin,
// |z| <= half_height. uv on the side: (radius * atan2(y, x), z + half_height); on the caps: (x, y).
struct Cylinder {
  Eigen::Isometry3f world_from_cylinder = Eigen::Isometry3f::Identity();
  float radius = 0.5f;
  float half_height = 0.5f;
};

using Shape = std::variant<Plane, Box, Sphere, Cylinder>;

// The nearest hit with t in (t_min, t_max), if any.
std::optional<ShapeHit> intersect(const Shape& shape, const Ray& ray, float t_min = 0.0f,
                                  float t_max = kInfinity);
// World bounds; infinite for an unbounded plane.
Aabb bounds(const Shape& shape);
// Throws InvalidArgument naming the bad field (non-unit axes, non-positive sizes, ...).
void validate(const Shape& shape);

// Helpers for building shapes: a bounded plane from its centre, two orthogonal edge directions
// and the full side lengths; an oriented box turned by `yaw` radians about the world z axis.
Plane make_rectangle(const Eigen::Vector3f& centre, const Eigen::Vector3f& u_direction,
                     const Eigen::Vector3f& v_direction, float u_length, float v_length);
Box make_box(const Eigen::Vector3f& centre, const Eigen::Vector3f& size, float yaw = 0.0f);
// A cylinder whose axis runs from `base` along `axis` (any length-1 direction) for `height`.
Cylinder make_cylinder(const Eigen::Vector3f& base, const Eigen::Vector3f& axis, float radius,
                       float height);

}  // namespace intrinsic::synth
