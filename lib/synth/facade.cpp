#include <cmath>
#include <cstdio>
#include <numbers>

#include "intrinsic/core/error.hpp"
#include "intrinsic/synth/presets.hpp"
#include "preset_helpers.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector3f;
using detail::jitter;
using detail::uniform;

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kWidth = 14.0f;    // building x in [-7, 7]
constexpr float kHeight = 10.6f;   // to the top of the cornice
constexpr float kStorey = 3.5f;
const Vector3f kX = Vector3f::UnitX(), kZ = Vector3f::UnitZ();
constexpr float kBays[] = {-4.95f, -1.65f, 1.65f, 4.95f};
constexpr float kPilasters[] = {-6.6f, -3.3f, 0.0f, 3.3f, 6.6f};

void add_building(Scene& scene, Random& random) {
  // Painted plaster in broad colour regions; the palette changes with the seed.
  const Vector3f palettes[3][2] = {{{0.78f, 0.58f, 0.36f}, {0.88f, 0.76f, 0.55f}},
                                   {{0.80f, 0.50f, 0.45f}, {0.90f, 0.70f, 0.62f}},
                                   {{0.82f, 0.72f, 0.38f}, {0.90f, 0.84f, 0.60f}}};
  const auto& palette = palettes[random.integer(0, 2)];
  scene.add("building", make_box({0, 4.0f, 0.5f * kHeight}, {kWidth, 8.0f, kHeight}),
            NoiseAlbedo{jitter(random, palette[0], 0.03), jitter(random, palette[1], 0.03), 2.0f, 4, random.next_u64()});
  const Vector3f stone = jitter(random, {0.82f, 0.80f, 0.74f}, 0.03);
  scene.add("plinth", make_box({0, -0.1f, 0.5f}, {kWidth, 0.2f, 1.0f}),
            StripesAlbedo{jitter(random, {0.62f, 0.60f, 0.56f}, 0.03), {0.30f, 0.29f, 0.27f}, 0.9f, 0.0f, 0.94f});
  const int trim = scene.add_material("stone_trim", UniformAlbedo{stone});
  scene.add_object("string_course_0", make_box({0, -0.15f, kStorey + 0.1f}, {kWidth + 0.2f, 0.3f, 0.2f}), trim);
  scene.add_object("string_course_1", make_box({0, -0.15f, 2 * kStorey + 0.1f}, {kWidth + 0.2f, 0.3f, 0.2f}), trim);
  scene.add_object("cornice", make_box({0, -0.3f, kHeight - 0.2f}, {kWidth + 0.6f, 0.6f, 0.4f}), trim);
  const int pilaster = scene.add_material("pilaster", UniformAlbedo{jitter(random, {0.86f, 0.84f, 0.78f}, 0.03)});
  for (std::size_t i = 0; i < std::size(kPilasters); ++i)
    scene.add_object("pilaster_" + std::to_string(i), make_box({kPilasters[i], -0.12f, 5.6f}, {0.5f, 0.24f, 9.2f}), pilaster);

  // Windows: glass with mullions in a frame, a sill below and a lintel above; louvred
  // shutters on the upper floors, one colour per floor.
  const int glass = scene.add_material(
      "window", StripesAlbedo{{0.06f, 0.08f, 0.11f}, {0.85f, 0.85f, 0.82f}, 0.4f, 0.0f, 0.88f});
  const Vector3f shutter_colours[] = {{0.15f, 0.35f, 0.20f}, {0.45f, 0.15f, 0.12f}, {0.18f, 0.28f, 0.45f}};
  for (int floor = 0; floor < 3; ++floor) {
    const float centre_z = floor * kStorey + (floor == 0 ? 2.0f : 1.9f);
    const Vector3f shutter = jitter(random, shutter_colours[random.integer(0, 2)], 0.04);
    const int shutter_material = floor == 0 ? -1 :
        scene.add_material("shutter_" + std::to_string(floor),
                           StripesAlbedo{shutter, 0.6f * shutter, 0.08f, 0.5f * kPi, 0.6f});
    for (std::size_t bay = 0; bay < std::size(kBays); ++bay) {
      const float x = kBays[bay];
      const std::string id = std::to_string(floor) + "_" + std::to_string(bay);
      scene.add_object("window_" + id, make_box({x, -0.02f, centre_z}, {1.2f, 0.04f, 1.8f}), glass);
      scene.add_object("sill_" + id, make_box({x, -0.12f, centre_z - 0.95f}, {1.5f, 0.24f, 0.1f}), trim);
      scene.add_object("lintel_" + id, make_box({x, -0.06f, centre_z + 1.02f}, {1.5f, 0.12f, 0.24f}), trim);
      if (shutter_material < 0) continue;
      for (const float side : {-1.0f, 1.0f})
        scene.add_object("shutter_" + id + (side < 0 ? "_left" : "_right"),
                         make_box({x + side * 0.92f, -0.03f, centre_z}, {0.6f, 0.05f, 1.8f}), shutter_material);
    }
  }

  // The arcade: a roof slab on columns in front of the ground floor.
  scene.add("arcade_roof", make_box({0, -1.5f, 4.0f}, {12.4f, 3.0f, 0.4f}), UniformAlbedo{stone});
  const int marble = scene.add_material("column_marble", NoiseAlbedo{{0.70f, 0.68f, 0.64f}, {0.88f, 0.86f, 0.80f}, 0.3f, 3,
                                                                     random.next_u64()});
  for (int i = 0; i < 5; ++i)
    scene.add_object("arcade_column_" + std::to_string(i), make_cylinder({-6.0f + 3.0f * i, -2.7f, 0.0f}, kZ, 0.22f, 3.8f), marble);

  // The side wing closes the courtyard on the right; brick-like courses.
  scene.add("wing", make_box({9.5f, 1.0f, 3.75f}, {4.0f, 14.0f, 7.5f}),
            CheckerAlbedo{jitter(random, {0.55f, 0.25f, 0.15f}, 0.04), jitter(random, {0.64f, 0.34f, 0.22f}, 0.04), {0.45f, 0.15f}});
}

void add_courtyard(Scene& scene, Random& random) {
  scene.add("ground", make_rectangle({0, -10.0f, 0}, kX, Vector3f::UnitY(), 80.0f, 80.0f),
            CheckerAlbedo{jitter(random, {0.45f, 0.43f, 0.40f}, 0.03), jitter(random, {0.56f, 0.53f, 0.48f}, 0.03), {1.2f, 1.2f}});
  const int column = scene.add_material("free_column", UniformAlbedo{jitter(random, {0.80f, 0.78f, 0.72f}, 0.04)});
  for (const float x : {-6.5f, 6.5f}) {
    const std::string side = x < 0 ? "left" : "right";
    scene.add_object("free_column_" + side, make_cylinder({x, -6.5f, 0.0f}, kZ, 0.25f, 4.0f), column);
    scene.add_object("free_column_ball_" + side, Sphere{{x, -6.5f, 4.35f}, 0.35f}, column);
  }
  const int fountain = scene.add_material("fountain_stone", NoiseAlbedo{{0.55f, 0.55f, 0.52f}, {0.75f, 0.73f, 0.68f}, 0.4f, 3,
                                                                        random.next_u64()});
  scene.add_object("fountain_basin", make_cylinder({0.0f, -7.0f, 0.0f}, kZ, 1.6f, 0.6f), fountain);
  scene.add_object("fountain_pillar", make_cylinder({0.0f, -7.0f, 0.6f}, kZ, 0.2f, 1.3f), fountain);
  scene.add_object("fountain_top", Sphere{{0.0f, -7.0f, 2.2f}, 0.35f}, fountain);

  const Vector3f sculpture(-3.2f + uniform(random, -0.3, 0.3), -4.5f + uniform(random, -0.3, 0.3), 0.0f);
  scene.add("pedestal", make_box(sculpture + Vector3f(0, 0, 0.6f), {0.9f, 0.9f, 1.2f}, uniform(random, -0.5, 0.5)),
            UniformAlbedo{{0.70f, 0.70f, 0.68f}});
  scene.add("sculpture", Sphere{sculpture + Vector3f(0, 0, 1.7f), 0.5f}, UniformAlbedo{jitter(random, {0.35f, 0.22f, 0.10f}, 0.03)});

  const Vector3f crates(3.5f + uniform(random, -0.3, 0.3), -4.5f + uniform(random, -0.3, 0.3), 0.0f);
  const float yaw = uniform(random, -0.6, 0.6);
  scene.add("crate_0", make_box(crates + Vector3f(0, 0, 0.45f), {0.9f, 0.9f, 0.9f}, yaw),
            CheckerAlbedo{{0.55f, 0.40f, 0.22f}, {0.45f, 0.30f, 0.15f}, {0.15f, 0.15f}});
  scene.add("crate_1", make_box(crates + Vector3f(0.05f, 0.05f, 1.25f), {0.7f, 0.7f, 0.7f}, yaw + uniform(random, 0.2, 0.5)),
            StripesAlbedo{jitter(random, {0.30f, 0.45f, 0.60f}, 0.04), {0.85f, 0.82f, 0.75f}, 0.12f, 0.0f, 0.5f});
  scene.add("crate_2", make_box(crates + Vector3f(1.1f, -0.7f, 0.3f), {0.8f, 0.6f, 0.6f}, yaw + 0.8f),
            UniformAlbedo{jitter(random, {0.60f, 0.20f, 0.15f}, 0.04)});

  // A large colour chart on a stand, facing the views.
  const ColorChartAlbedo chart{0.2f, 0.03f, {0.03f, 0.03f, 0.03f}};
  const Eigen::Vector2f size = chart.size();
  scene.add("chart_stand", make_box({-5.5f, -4.0f, 1.1f}, {1.6f, 0.15f, 2.2f}), UniformAlbedo{{0.25f, 0.25f, 0.25f}});
  scene.add("color_chart", make_rectangle({-5.5f, -4.085f, 1.5f}, kX, -kZ, size.x(), size.y()), chart);
}

struct KindRange {
  const char* name;
  double elevation[2], azimuth[2];
  Vector3f sun_color;
  double irradiance[2];
  float angular_radius;
  int samples_per_side;
  Vector3f zenith, horizon;
  double sky_strength[2];
};

// Sun elevation/azimuth in degrees; colours and strengths chosen so that the brightest surfaces
// stay just below 8-bit saturation.
const KindRange kKinds[] = {
    {"morning", {15, 30}, {-80, -40}, {1.0f, 0.82f, 0.68f}, {0.95, 1.15}, 0.0f, 1, {0.20f, 0.38f, 0.85f}, {0.85f, 0.78f, 0.70f}, {0.30, 0.40}},
    {"noon", {55, 70}, {-20, 20}, {1.0f, 0.98f, 0.95f}, {1.00, 1.20}, 0.0f, 1, {0.18f, 0.35f, 0.90f}, {0.75f, 0.80f, 0.90f}, {0.30, 0.40}},
    {"afternoon", {30, 45}, {30, 70}, {1.0f, 0.92f, 0.82f}, {0.95, 1.15}, 0.0f, 1, {0.22f, 0.40f, 0.85f}, {0.85f, 0.82f, 0.78f}, {0.30, 0.40}},
    {"sunset", {5, 12}, {50, 80}, {1.0f, 0.60f, 0.35f}, {0.80, 1.00}, 0.02f, 2, {0.30f, 0.30f, 0.60f}, {0.95f, 0.60f, 0.40f}, {0.25, 0.35}},
    {"overcast", {35, 60}, {-60, 60}, {0.95f, 0.95f, 1.0f}, {0.05, 0.15}, 0.2f, 2, {0.80f, 0.82f, 0.85f}, {0.80f, 0.82f, 0.85f}, {0.65, 0.80}},
};

}  // namespace

Scene facade_scene(const FacadeOptions& options) {
  Random random(hash64(options.seed, 0x66616361ULL));  // "faca"
  Scene scene;
  Random building = random.fork(1), courtyard = random.fork(2);
  add_building(scene, building);
  add_courtyard(scene, courtyard);
  return scene;
}

std::vector<CollectionView> facade_views(int count, std::uint64_t seed) {
  require(count >= 0, "facade_views: count must be >= 0");
  Random random = Random(hash64(seed, 0x66616361ULL)).fork(3);
  constexpr double kDegree = std::numbers::pi / 180.0;
  std::vector<CollectionView> views;
  for (int k = 0; k < count; ++k) {
    CollectionView view;
    char name[32];
    std::snprintf(name, sizeof(name), "view_%02d", k);
    view.name = name;
    // Ordered along a 70-degree arc around the facade's centre, so neighbours overlap.
    const double arc = (-35.0 + 70.0 * (k + 0.5) / count + random.uniform(-2.0, 2.0)) * kDegree;
    const double distance = random.uniform(16.0, 22.0);
    const Eigen::Vector3d eye(distance * std::sin(arc), -distance * std::cos(arc), random.uniform(1.5, 2.2));
    const Eigen::Vector3d target(random.uniform(-2.5, 2.5), 0.0, random.uniform(3.5, 5.5));
    view.world_from_camera = look_at(eye, target, random.uniform(-0.02, 0.02));

    const KindRange& kind = kKinds[k % std::size(kKinds)];
    view.lighting_kind = kind.name;
    view.sun_elevation_deg = random.uniform(kind.elevation[0], kind.elevation[1]);
    view.sun_azimuth_deg = random.uniform(kind.azimuth[0], kind.azimuth[1]);
    const double el = view.sun_elevation_deg * kDegree, az = view.sun_azimuth_deg * kDegree;
    DirectionalLight sun;
    sun.direction = Eigen::Vector3d(std::sin(az) * std::cos(el), -std::cos(az) * std::cos(el), std::sin(el)).cast<float>();
    sun.color = jitter(random, kind.sun_color, 0.02);
    sun.color /= sun.color.maxCoeff();
    sun.irradiance = uniform(random, kind.irradiance[0], kind.irradiance[1]);
    sun.angular_radius = kind.angular_radius;
    sun.samples_per_side = kind.samples_per_side;
    view.lighting.directional_lights.push_back(sun);
    view.lighting.sky.zenith = kind.zenith;
    view.lighting.sky.horizon = kind.horizon;
    view.lighting.sky.strength = uniform(random, kind.sky_strength[0], kind.sky_strength[1]);
    // 16 sky directions: coarse, but sky occlusion is low-frequency and each costs a shadow ray.
    view.lighting.sky.rings = 2;
    view.lighting.sky.segments = 8;
    view.lighting.sky.shadows = true;
    views.push_back(std::move(view));
  }
  return views;
}

}  // namespace intrinsic::synth
