#pragma once

// JSON descriptions of scenes and lights for the files the writers leave beside the images
// (not installed).

#include <nlohmann/json.hpp>

#include "intrinsic/synth/lighting.hpp"
#include "intrinsic/synth/scene.hpp"

namespace intrinsic::synth::detail {

// {"objects": [...], "materials": [...], "color_charts": [{object, patches: [{index, name,
// srgb8, albedo_linear, centre_world, corners_world, normal_world}]}]}
nlohmann::json describe(const Scene& scene);
// {"point_lights", "area_lights", "directional_lights", "sky", "ambient"}
nlohmann::json describe(const Lighting& lighting);
nlohmann::json to_json(const Eigen::Vector3f& v);
nlohmann::json to_json(const Eigen::Vector3d& v);

}  // namespace intrinsic::synth::detail
