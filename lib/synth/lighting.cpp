#include "intrinsic/synth/lighting.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector3f;

bool is_grey(const Vector3f& c) { return c.x() == c.y() && c.y() == c.z(); }
bool is_colour(const Vector3f& c) { return c.allFinite() && (c.array() >= 0.0f).all(); }
bool is_unit(const Vector3f& v) { return std::abs(v.norm() - 1.0f) < 1e-4f; }

void check(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw InvalidArgument("Lighting." + field + " is invalid: " + why);
}


std::string field(const char* list, std::size_t i, const char* member) {
  return std::string(list) + "[" + std::to_string(i) + "]." + member;
}

}  // namespace

Vector3f SkyLight::radiance(const Vector3f& direction) const {
  if (strength <= 0.0f || direction.z() < 0.0f) return Vector3f::Zero();
  return strength * (horizon + direction.z() * (zenith - horizon));
}

Vector3f Lighting::background(const Vector3f& direction) const { return sky.radiance(direction); }

bool Lighting::is_white() const {
  for (const auto& l : point_lights)
    if (!is_grey(l.color)) return false;
  for (const auto& l : area_lights)
    if (!is_grey(l.color)) return false;
  for (const auto& l : directional_lights)
    if (!is_grey(l.color)) return false;
  return is_grey(ambient) && (sky.strength <= 0.0f || (is_grey(sky.zenith) && is_grey(sky.horizon)));
}

void Lighting::validate() const {
  for (std::size_t i = 0; i < point_lights.size(); ++i) {
    const auto& l = point_lights[i];
    check(l.position.allFinite(), field("point_lights", i, "position"), "not finite");
    check(is_colour(l.color), field("point_lights", i, "color"), "must be finite and >= 0");
    check(std::isfinite(l.intensity) && l.intensity >= 0.0f, field("point_lights", i, "intensity"), "must be >= 0");
  }
  for (std::size_t i = 0; i < area_lights.size(); ++i) {
    const auto& l = area_lights[i];
    check(l.centre.allFinite(), field("area_lights", i, "centre"), "not finite");
    check(l.u_edge.cross(l.v_edge).norm() > 1e-8f, field("area_lights", i, "v_edge"),
          "the edges must span a rectangle");
    check(is_colour(l.color), field("area_lights", i, "color"), "must be finite and >= 0");
    check(std::isfinite(l.intensity) && l.intensity >= 0.0f, field("area_lights", i, "intensity"), "must be >= 0");
    check(l.samples_per_side >= 1 && l.samples_per_side <= 64, field("area_lights", i, "samples_per_side"),
          "must lie in [1, 64]");
  }
  for (std::size_t i = 0; i < directional_lights.size(); ++i) {
    const auto& l = directional_lights[i];
    check(is_unit(l.direction), field("directional_lights", i, "direction"), "must be a unit vector");
    check(is_colour(l.color), field("directional_lights", i, "color"), "must be finite and >= 0");
    check(std::isfinite(l.irradiance) && l.irradiance >= 0.0f, field("directional_lights", i, "irradiance"),
          "must be >= 0");
    check(l.angular_radius >= 0.0f && l.angular_radius < 0.5f,
          field("directional_lights", i, "angular_radius"), "must lie in [0, 0.5) radians");
    check(l.samples_per_side >= 1 && l.samples_per_side <= 64,
          field("directional_lights", i, "samples_per_side"), "must lie in [1, 64]");
  }
  check(std::isfinite(sky.strength) && sky.strength >= 0.0f, "sky.strength", "must be >= 0");
  check(is_colour(sky.zenith), "sky.zenith", "must be finite and >= 0");
  check(is_colour(sky.horizon), "sky.horizon", "must be finite and >= 0");
  check(sky.rings >= 1 && sky.rings <= 64, "sky.rings", "must lie in [1, 64]");
  check(sky.segments >= 1 && sky.segments <= 256, "sky.segments", "must lie in [1, 256]");
  check(is_colour(ambient), "ambient", "must be finite and >= 0");
}

}  // namespace intrinsic::synth
