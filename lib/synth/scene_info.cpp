#include "scene_info.hpp"

namespace intrinsic::synth::detail {
namespace {

using nlohmann::json;

json describe_shape(const Shape& shape) {
  return std::visit(
      [](const auto& s) -> json {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Plane>) {
          json j = {{"type", "plane"}, {"origin", to_json(s.origin)}, {"u_axis", to_json(s.u_axis)},
                    {"v_axis", to_json(s.v_axis)}, {"normal", to_json(s.normal())}};
          if (s.bounded()) j["size"] = {2.0f * s.half_extent.x(), 2.0f * s.half_extent.y()};
          return j;
        } else if constexpr (std::is_same_v<S, Box>) {
          const Eigen::Quaternionf q(s.world_from_box.linear());
          return {{"type", "box"}, {"centre", to_json(s.world_from_box.translation().eval())},
                  {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}}, {"size", to_json((2.0f * s.half_size).eval())}};
        } else if constexpr (std::is_same_v<S, Sphere>) {
          return {{"type", "sphere"}, {"centre", to_json(s.centre)}, {"radius", s.radius}};
        } else {
          return {{"type", "cylinder"}, {"centre", to_json(s.world_from_cylinder.translation().eval())},
                  {"axis", to_json((s.world_from_cylinder.linear() * Eigen::Vector3f::UnitZ()).eval())},
                  {"radius", s.radius}, {"height", 2.0f * s.half_height}};
        }
      },
      shape);
}

json describe_albedo(const Albedo& albedo) {
  return std::visit(
      [](const auto& a) -> json {
        using A = std::decay_t<decltype(a)>;
        if constexpr (std::is_same_v<A, UniformAlbedo>) {
          return {{"type", "uniform"}, {"color", to_json(a.color)}};
        } else if constexpr (std::is_same_v<A, CheckerAlbedo>) {
          return {{"type", "checker"}, {"first", to_json(a.first)}, {"second", to_json(a.second)}, {"cell", {a.cell.x(), a.cell.y()}}};
        } else if constexpr (std::is_same_v<A, StripesAlbedo>) {
          return {{"type", "stripes"}, {"first", to_json(a.first)}, {"second", to_json(a.second)},
                  {"period", a.period}, {"angle", a.angle}, {"duty", a.duty}};
        } else if constexpr (std::is_same_v<A, NoiseAlbedo>) {
          return {{"type", "value_noise"}, {"first", to_json(a.first)}, {"second", to_json(a.second)},
                  {"cell", a.cell}, {"octaves", a.octaves}, {"seed", a.seed}};
        } else {
          return {{"type", "color_chart"}, {"patch", a.patch}, {"gap", a.gap}, {"board", to_json(a.board)}};
        }
      },
      albedo);
}

// The 24 patches of a chart drawn on a bounded plane, in world coordinates.
json describe_chart(const Plane& plane, const ColorChartAlbedo& chart) {
  const Eigen::Vector3f corner = plane.origin - plane.half_extent.x() * plane.u_axis - plane.half_extent.y() * plane.v_axis;
  auto world = [&](const Eigen::Vector2f& uv) { return (corner + uv.x() * plane.u_axis + uv.y() * plane.v_axis).eval(); };
  json patches = json::array();
  for (int i = 0; i < 24; ++i) {
    const Eigen::Vector2f c = chart.patch_centre(i);
    const float h = 0.5f * chart.patch;
    json corners = json::array();
    for (const Eigen::Vector2f& offset : {Eigen::Vector2f(-h, -h), Eigen::Vector2f(h, -h), Eigen::Vector2f(h, h), Eigen::Vector2f(-h, h)})
      corners.push_back(to_json(world(c + offset)));
    const auto& patch = color_chart_patches()[static_cast<std::size_t>(i)];
    patches.push_back({{"index", i + 1}, {"name", patch.name}, {"srgb8", patch.srgb8},
                       {"albedo_linear", to_json(color_chart_albedo(i))}, {"centre_world", to_json(world(c))},
                       {"corners_world", corners}, {"normal_world", to_json(plane.normal())}});
  }
  return patches;
}

}  // namespace

json to_json(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }
json to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json describe(const Scene& scene) {
  json objects = json::array(), materials = json::array(), charts = json::array();
  for (std::size_t i = 0; i < scene.objects().size(); ++i) {
    const Object& object = scene.objects()[i];
    objects.push_back({{"id", i + 1}, {"name", object.name}, {"material_id", object.material + 1}, {"shape", describe_shape(object.shape)}});
    const Albedo& albedo = scene.materials()[static_cast<std::size_t>(object.material)].albedo;
    const auto* plane = std::get_if<Plane>(&object.shape);
    const auto* chart = std::get_if<ColorChartAlbedo>(&albedo);
    if (plane && chart && plane->bounded())
      charts.push_back({{"object", object.name}, {"object_id", i + 1}, {"patches", describe_chart(*plane, *chart)}});
  }
  for (std::size_t i = 0; i < scene.materials().size(); ++i)
    materials.push_back({{"id", i + 1}, {"name", scene.materials()[i].name}, {"albedo", describe_albedo(scene.materials()[i].albedo)}});
  return {{"objects", objects}, {"materials", materials}, {"color_charts", charts},
          {"ids", "object_id / material_id = index + 1; 0 = no surface"}};
}

json describe(const Lighting& lighting) {
  json points = json::array(), areas = json::array(), suns = json::array();
  for (const auto& l : lighting.point_lights)
    points.push_back({{"position", to_json(l.position)}, {"color", to_json(l.color)}, {"intensity", l.intensity}});
  for (const auto& l : lighting.area_lights)
    areas.push_back({{"centre", to_json(l.centre)}, {"u_edge", to_json(l.u_edge)}, {"v_edge", to_json(l.v_edge)},
                     {"color", to_json(l.color)}, {"intensity", l.intensity}, {"samples_per_side", l.samples_per_side}});
  for (const auto& l : lighting.directional_lights)
    suns.push_back({{"direction", to_json(l.direction)}, {"color", to_json(l.color)}, {"irradiance", l.irradiance},
                    {"angular_radius", l.angular_radius}, {"samples_per_side", l.samples_per_side}});
  const SkyLight& sky = lighting.sky;
  return {{"point_lights", points},
          {"area_lights", areas},
          {"directional_lights", suns},
          {"sky", {{"zenith", to_json(sky.zenith)}, {"horizon", to_json(sky.horizon)}, {"strength", sky.strength},
                   {"rings", sky.rings}, {"segments", sky.segments}, {"shadows", sky.shadows}}},
          {"ambient", to_json(lighting.ambient)}};
}

}  // namespace intrinsic::synth::detail
