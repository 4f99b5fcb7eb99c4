#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace intrinsic::synth {

// Light sources. Every light adds `shading` (the factor that multiplies albedo, per colour
// channel) at a Lambertian surface point x with unit normal n; visibility V is tested with
// shadow rays toward fixed, deterministic samples, so shading is a function of the surface point
// alone (the same from every view) and the same for every run and thread count. Lights are
// invisible to camera rays.

// shading += intensity · color · max(0, n·l) / d² (l: unit vector to the light, d: distance);
// a hard shadow.
struct PointLight {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector3f color = Eigen::Vector3f::Ones();
  float intensity = 1.0f;
};

// A one-sided rectangular emitter at `centre` with full edge vectors `u_edge`, `v_edge`,
// emitting toward u_edge × v_edge. Sampled at the centres of a samples_per_side² grid:
// shading += intensity · color · mean_s[V_s · max(0, n·l_s) · max(0, -m·l_s) / d_s²]
// (m: the emitter's unit normal), which tends to a point light of the same intensity, seen
// along m, as the light shrinks. Soft shadows.
struct AreaLight {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  Eigen::Vector3f u_edge = Eigen::Vector3f::UnitX();
  Eigen::Vector3f v_edge = -Eigen::Vector3f::UnitY();  // emits toward -z by default
  Eigen::Vector3f color = Eigen::Vector3f::Ones();
  float intensity = 1.0f;
  int samples_per_side = 4;
};

// A distant light (the sun): shading += irradiance · color · mean_s[V_s · max(0, n·ω_s)], with
// directions ω_s spread over a cone of `angular_radius` radians around `direction` (the unit
// vector toward the light) by a concentric map of a samples_per_side² grid; 0 radius or one
// sample per side gives a hard shadow.
struct DirectionalLight {
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f color = Eigen::Vector3f::Ones();
  float irradiance = 1.0f;
  float angular_radius = 0.0f;
  int samples_per_side = 1;
};

// A sky dome over the upper hemisphere (world +z up) with radiance
// L(ω) = strength · (horizon + (zenith − horizon) · ω_z), nothing below the horizon.
// shading += (1/π) ∫ L(ω) V(ω) max(0, n·ω) dω, estimated with rings × segments directions of
// equal solid angle (rings uniform in ω_z, segments uniform in azimuth, odd rings turned by half
// a segment). Without shadows an unoccluded, uniform sky gives (1 + n_z)/2 · L in the limit.
// The sky is also the background seen by camera rays that miss the scene.
struct SkyLight {
  Eigen::Vector3f zenith = Eigen::Vector3f::Ones();
  Eigen::Vector3f horizon = Eigen::Vector3f::Ones();
  float strength = 0.0f;  // 0: no sky
  int rings = 4;
  int segments = 16;
  bool shadows = true;  // test visibility (sky occlusion); false: the dome is never blocked

  Eigen::Vector3f radiance(const Eigen::Vector3f& direction) const;
};

// The lighting of one frame or photo.
struct Lighting {
  std::vector<PointLight> point_lights;
  std::vector<AreaLight> area_lights;
  std::vector<DirectionalLight> directional_lights;
  SkyLight sky;
  // Added everywhere, unshadowed: the stand-in for interreflections.
  Eigen::Vector3f ambient = Eigen::Vector3f::Zero();

  // The radiance a camera ray sees when it misses every surface.
  Eigen::Vector3f background(const Eigen::Vector3f& direction) const;
  // True when every light's colour (and the sky's and ambient's) is grey (r = g = b): then the
  // rendered shading is exactly grey.
  bool is_white() const;
  // Throws InvalidArgument naming the bad field, e.g. "Lighting.area_lights[1].samples_per_side".
  void validate() const;
};

}  // namespace intrinsic::synth
