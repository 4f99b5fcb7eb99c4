#include <cmath>
#include <numbers>

#include "intrinsic/core/error.hpp"
#include "intrinsic/synth/presets.hpp"
#include "preset_helpers.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector3f;
using detail::jitter;
using detail::place;
using detail::uniform;

constexpr float kHalf = 2.5f;    // the room spans [-kHalf, kHalf] in x and y
constexpr float kHeight = 2.6f;  // floor z = 0 to ceiling
constexpr float kTableTop = 0.75f;
const Vector3f kX = Vector3f::UnitX(), kY = Vector3f::UnitY(), kZ = Vector3f::UnitZ();

// Where the camera path circles; the table stands here (up to the seed's small offset).
const Eigen::Vector3d kOrbitCentre(0.0, 0.3, 0.75);

void add_walls(Scene& scene, Random& random) {
  scene.add("floor", make_rectangle(Vector3f::Zero(), kX, kY, 2 * kHalf, 2 * kHalf),
            CheckerAlbedo{jitter(random, {0.52f, 0.38f, 0.25f}, 0.04), jitter(random, {0.36f, 0.25f, 0.16f}, 0.04), {0.5f, 0.5f}});
  scene.add("ceiling", make_rectangle({0, 0, kHeight}, kX, kY, 2 * kHalf, 2 * kHalf), UniformAlbedo{{0.8f, 0.8f, 0.78f}});
  const float mid = 0.5f * kHeight;
  scene.add("wall_back", make_rectangle({0, kHalf, mid}, kX, kZ, 2 * kHalf, kHeight),
            UniformAlbedo{jitter(random, {0.70f, 0.68f, 0.60f}, 0.05)});
  scene.add("wall_front", make_rectangle({0, -kHalf, mid}, kX, kZ, 2 * kHalf, kHeight),
            UniformAlbedo{jitter(random, {0.62f, 0.66f, 0.70f}, 0.05)});
  scene.add("wall_left", make_rectangle({-kHalf, 0, mid}, kY, kZ, 2 * kHalf, kHeight),
            StripesAlbedo{jitter(random, {0.75f, 0.70f, 0.55f}, 0.04), jitter(random, {0.58f, 0.52f, 0.42f}, 0.04), 0.3f, 0.0f, 0.5f});
  scene.add("wall_right", make_rectangle({kHalf, 0, mid}, kY, kZ, 2 * kHalf, kHeight),
            NoiseAlbedo{jitter(random, {0.52f, 0.58f, 0.48f}, 0.04), jitter(random, {0.72f, 0.74f, 0.64f}, 0.04), 0.6f, 4,
                        random.next_u64()});
  // Skirting boards: small steps where walls meet the floor.
  const int skirting = scene.add_material("skirting", UniformAlbedo{{0.88f, 0.88f, 0.85f}});
  constexpr float kDepth = 0.02f, kTall = 0.1f;
  scene.add_object("skirting_back", make_box({0, kHalf - 0.5f * kDepth, 0.5f * kTall}, {2 * kHalf, kDepth, kTall}), skirting);
  scene.add_object("skirting_front", make_box({0, -kHalf + 0.5f * kDepth, 0.5f * kTall}, {2 * kHalf, kDepth, kTall}), skirting);
  scene.add_object("skirting_left", make_box({-kHalf + 0.5f * kDepth, 0, 0.5f * kTall}, {kDepth, 2 * kHalf, kTall}), skirting);
  scene.add_object("skirting_right", make_box({kHalf - 0.5f * kDepth, 0, 0.5f * kTall}, {kDepth, 2 * kHalf, kTall}), skirting);
  // Pictures hang 5 mm in front of the walls; v runs down so the patterns read upright.
  scene.add("poster", make_rectangle({-0.9f, kHalf - 0.005f, 1.5f}, kX, -kZ, 1.3f, 0.9f),
            NoiseAlbedo{jitter(random, {0.80f, 0.25f, 0.10f}, 0.05), jitter(random, {0.10f, 0.35f, 0.75f}, 0.05), 0.12f, 3,
                        random.next_u64()});
  scene.add("painting", make_rectangle({0.8f, -kHalf + 0.005f, 1.4f}, -kX, -kZ, 1.0f, 0.7f),
            StripesAlbedo{jitter(random, {0.20f, 0.50f, 0.30f}, 0.05), jitter(random, {0.85f, 0.80f, 0.30f}, 0.05), 0.12f, 0.7f, 0.4f});
}

void add_table(Scene& scene, Random& random) {
  const Vector3f centre(uniform(random, -0.08, 0.08), static_cast<float>(kOrbitCentre.y()) + uniform(random, -0.08, 0.08), 0.0f);
  const float yaw = uniform(random, -0.12, 0.12);
  constexpr float kThick = 0.04f, kLeg = 0.05f;
  scene.add("table_top", make_box(centre + Vector3f(0, 0, kTableTop - 0.5f * kThick), {1.4f, 0.8f, kThick}, yaw),
            StripesAlbedo{{0.55f, 0.38f, 0.24f}, {0.47f, 0.32f, 0.20f}, 0.12f, 0.0f, 0.6f});
  const int leg = scene.add_material("table_leg", UniformAlbedo{{0.25f, 0.18f, 0.12f}});
  const float leg_height = kTableTop - kThick;
  int i = 0;
  for (const float sx : {-1.0f, 1.0f})
    for (const float sy : {-1.0f, 1.0f})
      scene.add_object("table_leg_" + std::to_string(i++),
                       make_box(place(centre, yaw, {sx * 0.65f, sy * 0.35f, 0.5f * leg_height}), {kLeg, kLeg, leg_height}, yaw), leg);

  // The colour chart leans back by 15 degrees on the table's rear half, facing -y.
  const ColorChartAlbedo chart;
  const Eigen::Vector2f size = chart.size();
  const float chart_yaw = yaw + uniform(random, -0.2, 0.2);
  const float tilt = 15.0f * std::numbers::pi_v<float> / 180.0f;
  const Eigen::AngleAxisf turn(chart_yaw, kZ);
  const Vector3f up = turn * Vector3f(0, std::sin(tilt), std::cos(tilt));  // along the board, upward
  const Vector3f bottom = place(centre, yaw, {0.15f, 0.2f, kTableTop + 0.001f});
  scene.add("color_chart", make_rectangle(bottom + 0.5f * size.y() * up, turn * kX, -up, size.x(), size.y()), chart);

  auto on_table = [&](float x, float y, float height) { return place(centre, yaw, {x, y, kTableTop + 0.5f * height}); };
  scene.add("box_stripes", make_box(on_table(-0.4f, -0.1f, 0.18f), {0.25f, 0.2f, 0.18f}, yaw + uniform(random, 0.2, 0.5)),
            StripesAlbedo{jitter(random, {0.90f, 0.75f, 0.20f}, 0.05), jitter(random, {0.20f, 0.25f, 0.60f}, 0.05), 0.06f, 0.0f, 0.5f});
  scene.add("box_blue", make_box(on_table(0.5f, -0.18f, 0.1f), {0.15f, 0.15f, 0.1f}, yaw + uniform(random, -0.4, 0.4)),
            UniformAlbedo{jitter(random, {0.10f, 0.30f, 0.70f}, 0.05)});
  scene.add("sphere_table", Sphere{on_table(0.05f, -0.2f, 0.18f), 0.09f}, UniformAlbedo{jitter(random, {0.75f, 0.20f, 0.15f}, 0.05)});
  scene.add("cylinder_table", make_cylinder(on_table(-0.45f, 0.22f, 0.0f), kZ, 0.05f, 0.22f),
            UniformAlbedo{jitter(random, {0.30f, 0.60f, 0.50f}, 0.05)});
}

void add_floor_objects(Scene& scene, Random& random) {
  scene.add("box_checker",
            make_box({-1.3f + uniform(random, -0.1, 0.1), 1.0f + uniform(random, -0.1, 0.1), 0.25f}, {0.5f, 0.5f, 0.5f},
                     uniform(random, 0.3, 0.7)),
            CheckerAlbedo{jitter(random, {0.80f, 0.15f, 0.10f}, 0.05), jitter(random, {0.90f, 0.85f, 0.75f}, 0.05), {0.125f, 0.125f}});
  scene.add("box_noise",
            make_box({1.35f + uniform(random, -0.1, 0.1), 1.25f + uniform(random, -0.1, 0.1), 0.2f}, {0.7f, 0.45f, 0.4f},
                     uniform(random, -0.5, -0.1)),
            NoiseAlbedo{jitter(random, {0.20f, 0.45f, 0.25f}, 0.05), jitter(random, {0.60f, 0.75f, 0.35f}, 0.05), 0.1f, 3,
                        random.next_u64()});
  scene.add("cabinet", make_box({2.22f, -0.8f + uniform(random, -0.1, 0.1), 0.6f}, {0.5f, 0.9f, 1.2f}),
            UniformAlbedo{jitter(random, {0.35f, 0.40f, 0.55f}, 0.05)});
  scene.add("sphere_floor", Sphere{{0.9f + uniform(random, -0.1, 0.1), -0.8f + uniform(random, -0.1, 0.1), 0.25f}, 0.25f},
            UniformAlbedo{{0.85f, 0.85f, 0.80f}});
  const float roll_yaw = uniform(random, -0.4, 0.4);
  scene.add("cylinder_floor",
            make_cylinder({-1.4f, -0.5f + uniform(random, -0.1, 0.1), 0.15f}, {std::cos(roll_yaw), std::sin(roll_yaw), 0.0f}, 0.15f, 0.8f),
            StripesAlbedo{jitter(random, {0.85f, 0.50f, 0.20f}, 0.05), jitter(random, {0.30f, 0.20f, 0.15f}, 0.05), 0.1f,
                          0.5f * std::numbers::pi_v<float>, 0.5f});
  scene.add("floor_lamp", make_cylinder({-2.0f, -2.0f, 0.0f}, kZ, 0.12f, 1.6f), UniformAlbedo{{0.6f, 0.6f, 0.62f}});
}

}  // namespace

Scene room_scene(const RoomOptions& options) {
  Random random(hash64(options.seed, 0x726f6f6dULL));  // "room"
  Scene scene;
  Random walls = random.fork(1), table = random.fork(2), floor_objects = random.fork(3);
  add_walls(scene, walls);
  add_table(scene, table);
  add_floor_objects(scene, floor_objects);
  return scene;
}

Lighting room_lighting(const RoomOptions& options) {
  Random random = Random(hash64(options.seed, 0x726f6f6dULL)).fork(4);
  const bool c = options.colored_lights;
  Lighting lighting;
  AreaLight key;
  key.centre = {-0.5f + uniform(random, -0.2, 0.2), uniform(random, -0.2, 0.2), kHeight - 0.02f};
  key.u_edge = {1.0f, 0.0f, 0.0f};
  key.v_edge = {0.0f, -0.6f, 0.0f};  // u × v points down
  key.color = c ? Vector3f(1.0f, 0.95f, 0.88f) : Vector3f::Ones();
  key.intensity = 3.5f;
  key.samples_per_side = 4;
  AreaLight fill = key;
  fill.centre = {1.5f + uniform(random, -0.2, 0.2), 1.3f + uniform(random, -0.2, 0.2), kHeight - 0.05f};
  fill.u_edge = {0.5f, 0.0f, 0.0f};
  fill.v_edge = {0.0f, -0.5f, 0.0f};
  fill.color = c ? Vector3f(1.0f, 0.78f, 0.55f) : Vector3f::Ones();
  fill.intensity = 1.2f;
  fill.samples_per_side = 3;
  lighting.area_lights = {key, fill};
  lighting.point_lights.push_back(
      {{-1.8f + uniform(random, -0.1, 0.1), -1.6f + uniform(random, -0.1, 0.1), 2.0f}, c ? Vector3f(0.9f, 0.95f, 1.0f) : Vector3f::Ones(), 0.5f});
  lighting.ambient = c ? Vector3f(0.09f, 0.10f, 0.12f) : Vector3f::Constant(0.1f);
  return lighting;
}

std::vector<Rigid3d> room_trajectory(int frames, std::uint64_t seed, double frame_rate) {
  require(frames >= 0, "room_trajectory: frames must be >= 0");
  require(frame_rate > 0.0, "room_trajectory: frame_rate must be > 0");
  Random random = Random(hash64(seed, 0x726f6f6dULL)).fork(5);
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  // Low-frequency wobble: three sinusoids per coordinate with seeded phases.
  struct Wobble {
    double phase[3][3];
    Eigen::Vector3d at(double t, const double (&amplitude)[3], const double (&frequency)[3]) const {
      Eigen::Vector3d out = Eigen::Vector3d::Zero();
      for (int axis = 0; axis < 3; ++axis)
        for (int k = 0; k < 3; ++k) out[axis] += amplitude[k] * std::sin(kTwoPi * frequency[k] * t + phase[axis][k]);
      return out;
    }
  };
  auto make_wobble = [&] {
    Wobble w;
    for (auto& axis : w.phase)
      for (double& p : axis) p = random.uniform(0.0, kTwoPi);
    return w;
  };
  const Wobble eye_wobble = make_wobble(), target_wobble = make_wobble();
  const double phases[5] = {random.uniform(0.0, kTwoPi), random.uniform(0.0, kTwoPi), random.uniform(0.0, kTwoPi),
                            random.uniform(0.0, kTwoPi), random.uniform(0.0, kTwoPi)};
  const double start_angle = -0.5 * std::numbers::pi - 0.5 + random.uniform(-0.2, 0.2);
  constexpr double kAngularSpeed = 0.3;  // rad/s: ~0.57 m/s at the orbit radius
  constexpr double kEase = 1.0;          // s to reach full speed from rest

  std::vector<Rigid3d> poses;
  poses.reserve(static_cast<std::size_t>(frames));
  for (int k = 0; k < frames; ++k) {
    const double t = k / frame_rate;
    const double travelled = t < kEase ? t * t / (2.0 * kEase) : t - 0.5 * kEase;
    const double angle = start_angle + kAngularSpeed * travelled;
    const double radius = 1.85 + 0.12 * std::sin(kTwoPi * 0.05 * t + phases[0]);
    const double height = 1.35 + 0.08 * std::sin(kTwoPi * 0.11 * t + phases[1]);
    const Eigen::Vector3d eye = Eigen::Vector3d(kOrbitCentre.x() + radius * std::cos(angle),
                                                kOrbitCentre.y() + radius * std::sin(angle), height) +
                                eye_wobble.at(t, {0.015, 0.008, 0.003}, {0.31, 0.67, 1.37});
    const Eigen::Vector3d target = Eigen::Vector3d(kOrbitCentre.x() + 0.15 * std::sin(kTwoPi * 0.07 * t + phases[2]),
                                                   kOrbitCentre.y() + 0.10 * std::sin(kTwoPi * 0.09 * t + phases[3]), 0.8) +
                                   target_wobble.at(t, {0.04, 0.02, 0.008}, {0.23, 0.59, 1.13});
    const double roll = 0.03 * std::sin(kTwoPi * 0.19 * t + phases[4]) + 0.01 * std::sin(kTwoPi * 0.53 * t + phases[0]);
    poses.push_back(look_at(eye, target, roll));
  }
  return poses;
}

}  // namespace intrinsic::synth
