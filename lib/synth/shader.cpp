#include "intrinsic/synth/shader.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <utility>

namespace intrinsic::synth {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

constexpr float kPi = std::numbers::pi_v<float>;

// Shirley and Chiu's concentric map of [-1, 1]^2 onto the unit disc (keeps strata compact).
Vector2f concentric_disc(float a, float b) {
  if (a == 0.0f && b == 0.0f) return Vector2f::Zero();
  float r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = kPi / 4.0f * (b / a);
  } else {
    r = b;
    phi = kPi / 2.0f - kPi / 4.0f * (a / b);
  }
  return {r * std::cos(phi), r * std::sin(phi)};
}

// Two unit vectors completing `axis` to an orthonormal frame.
std::pair<Vector3f, Vector3f> frame_around(const Vector3f& axis) {
  const Vector3f helper = std::abs(axis.z()) < 0.9f ? Vector3f::UnitZ() : Vector3f::UnitX();
  const Vector3f e1 = axis.cross(helper).normalized();
  return {e1, axis.cross(e1)};
}

// The centre of cell i of n cells on [-1, 1].
float cell_centre(int i, int n) { return (2.0f * static_cast<float>(i) + 1.0f) / static_cast<float>(n) - 1.0f; }

}  // namespace

Shader::Shader(const Scene& scene, Lighting lighting) : scene_(scene), lighting_(std::move(lighting)) {
  lighting_.validate();
  const Lighting& lights = lighting_;
  auto add_group = [&](std::size_t first) {
    PositionGroup group{first, positions_.size() - first, Aabb{}};
    for (std::size_t k = first; k < positions_.size(); ++k) group.bounds.extend(positions_[k].position);
    groups_.push_back(group);
  };
  for (const PointLight& light : lights.point_lights) {
    const std::size_t first = positions_.size();
    positions_.push_back({light.position, Vector3f::Zero(), light.intensity * light.color});
    add_group(first);
  }
  for (const AreaLight& light : lights.area_lights) {
    const std::size_t first = positions_.size();
    const int n = light.samples_per_side;
    const Vector3f weight = light.intensity * light.color / static_cast<float>(n * n);
    const Vector3f normal = light.u_edge.cross(light.v_edge).normalized();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        positions_.push_back({light.centre + 0.5f * cell_centre(i, n) * light.u_edge + 0.5f * cell_centre(j, n) * light.v_edge,
                              normal, weight});
    add_group(first);
  }
  for (const DirectionalLight& light : lights.directional_lights) {
    const int n = light.angular_radius > 0.0f ? light.samples_per_side : 1;
    const Vector3f weight = light.irradiance * light.color / static_cast<float>(n * n);
    const auto [e1, e2] = frame_around(light.direction);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const Vector2f disc = n > 1 ? concentric_disc(cell_centre(i, n), cell_centre(j, n)) : Vector2f::Zero();
        // Polar angle proportional to the disc radius: the cone of half-angle angular_radius.
        const float theta = disc.norm() * light.angular_radius;
        const float phi = std::atan2(disc.y(), disc.x());
        const Vector3f direction =
            std::cos(theta) * light.direction + std::sin(theta) * (std::cos(phi) * e1 + std::sin(phi) * e2);
        directions_.push_back({direction.normalized(), weight, true});
      }
    }
  }
  const SkyLight& sky = lights.sky;
  if (sky.strength > 0.0f) {
    // Equal solid angle 2π/K per direction: (1/π) Σ L V cos · 2π/K = Σ L V cos · 2/K.
    const int count = sky.rings * sky.segments;
    for (int ring = 0; ring < sky.rings; ++ring) {
      const float z = 1.0f - (static_cast<float>(ring) + 0.5f) / static_cast<float>(sky.rings);
      const float radius = std::sqrt(std::max(0.0f, 1.0f - z * z));
      for (int segment = 0; segment < sky.segments; ++segment) {
        const float phi = 2.0f * kPi * (static_cast<float>(segment) + 0.5f + 0.5f * static_cast<float>(ring % 2)) /
                          static_cast<float>(sky.segments);
        const Vector3f direction(radius * std::cos(phi), radius * std::sin(phi), z);
        directions_.push_back({direction, sky.radiance(direction) * (2.0f / static_cast<float>(count)), sky.shadows});
      }
    }
  }
}

float Shader::shadow_offset(const Vector3f& point) { return 1e-4f * (1.0f + point.cwiseAbs().maxCoeff()); }

Vector3f Shader::direct(const Vector3f& point, const Vector3f& normal) const {
  const float offset = shadow_offset(point);
  const Vector3f origin = point + offset * normal;
  Vector3f sum = Vector3f::Zero();
  for (const PositionGroup& group : groups_) {
    // Every shadow ray of the group runs inside the box around the origin and the light's
    // samples, so only the objects overlapping it can block one: one search of the hierarchy per
    // light instead of one per sample, with the same answers.
    Aabb region = group.bounds;
    region.extend(origin);
    std::array<int, 32> buffer;
    const std::size_t found = scene_.objects_overlapping(region, buffer);
    const std::span<const int> candidates(buffer.data(), std::min(found, buffer.size()));
    const bool use_candidates = found <= buffer.size();
    for (std::size_t k = group.first; k < group.first + group.count; ++k) {
      const PositionSample& s = positions_[k];
      const Vector3f to_light = s.position - point;
      const float distance_squared = to_light.squaredNorm();
      const float distance = std::sqrt(distance_squared);
      const Vector3f l = to_light / distance;
      const float cosine = normal.dot(l);
      if (cosine <= 0.0f) continue;
      const float emitter = s.emitter_normal.isZero() ? 1.0f : -s.emitter_normal.dot(l);
      if (emitter <= 0.0f) continue;
      const Ray ray{origin, l};
      if (use_candidates ? scene_.occluded_by(candidates, ray, 0.0f, distance - offset)
                         : scene_.occluded(ray, 0.0f, distance - offset))
        continue;
      sum += s.weight * (cosine * emitter / distance_squared);
    }
  }
  for (const DirectionSample& s : directions_) {
    const float cosine = normal.dot(s.direction);
    if (cosine <= 0.0f) continue;
    if (s.shadowed && scene_.occluded(Ray{origin, s.direction}, 0.0f, kInfinity)) continue;
    sum += s.weight * cosine;
  }
  return sum;
}

Vector3f Shader::shading(const Vector3f& point, const Vector3f& normal) const {
  return lighting_.ambient + direct(point, normal);
}

}  // namespace intrinsic::synth
