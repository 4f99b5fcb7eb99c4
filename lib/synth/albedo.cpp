#include "intrinsic/synth/albedo.hpp"

#include <cmath>
#include <string>

#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/synth/random.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

constexpr int kChartColumns = 6;
constexpr int kChartRows = 4;

std::int64_t floor_index(float x) { return static_cast<std::int64_t>(std::floor(static_cast<double>(x))); }

Vector3f mix(const Vector3f& a, const Vector3f& b, float w) { return a + w * (b - a); }

float lattice_value(std::uint64_t seed, int octave, std::int64_t i, std::int64_t j) {
  return static_cast<float>(to_unit(hash64(seed, static_cast<std::uint64_t>(octave),
                                           static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j))));
}

float smoothstep(float s) { return s * s * (3.0f - 2.0f * s); }

float noise_octave(std::uint64_t seed, int octave, float x, float y) {
  const std::int64_t i = floor_index(x), j = floor_index(y);
  const float sx = smoothstep(x - static_cast<float>(i));
  const float sy = smoothstep(y - static_cast<float>(j));
  const float v00 = lattice_value(seed, octave, i, j), v10 = lattice_value(seed, octave, i + 1, j);
  const float v01 = lattice_value(seed, octave, i, j + 1), v11 = lattice_value(seed, octave, i + 1, j + 1);
  const float bottom = v00 + sx * (v10 - v00);
  const float top = v01 + sx * (v11 - v01);
  return bottom + sy * (top - bottom);
}

Vector3f evaluate_one(const UniformAlbedo& a, const Vector2f&) { return a.color; }

Vector3f evaluate_one(const CheckerAlbedo& a, const Vector2f& uv) {
  const std::int64_t i = floor_index(uv.x() / a.cell.x()), j = floor_index(uv.y() / a.cell.y());
  return ((i + j) & 1) == 0 ? a.first : a.second;
}

Vector3f evaluate_one(const StripesAlbedo& a, const Vector2f& uv) {
  const float s = (uv.x() * std::cos(a.angle) + uv.y() * std::sin(a.angle)) / a.period;
  return s - std::floor(s) < a.duty ? a.first : a.second;
}

Vector3f evaluate_one(const NoiseAlbedo& a, const Vector2f& uv) { return mix(a.first, a.second, value_noise(a, uv)); }

Vector3f evaluate_one(const ColorChartAlbedo& a, const Vector2f& uv) {
  const auto patch = a.patch_at(uv);
  return patch ? color_chart_albedo(*patch) : a.board;
}

bool is_reflectance(const Vector3f& c) { return c.allFinite() && (c.array() >= 0.0f).all() && (c.array() <= 1.0f).all(); }

void check(bool ok, const std::string& field) {
  if (!ok) throw InvalidArgument("synth albedo: " + field + " is invalid");
}

}  // namespace

Vector2f ColorChartAlbedo::size() const {
  return {gap + kChartColumns * (patch + gap), gap + kChartRows * (patch + gap)};
}

std::optional<int> ColorChartAlbedo::patch_at(const Vector2f& uv) const {
  const float pitch = patch + gap;
  const float u = uv.x() - gap, v = uv.y() - gap;
  const std::int64_t column = floor_index(u / pitch), row = floor_index(v / pitch);
  if (column < 0 || column >= kChartColumns || row < 0 || row >= kChartRows) return std::nullopt;
  if (u - static_cast<float>(column) * pitch > patch || v - static_cast<float>(row) * pitch > patch) return std::nullopt;
  return static_cast<int>(row * kChartColumns + column);
}

Vector2f ColorChartAlbedo::patch_centre(int index) const {
  require(index >= 0 && index < kChartColumns * kChartRows, "ColorChartAlbedo::patch_centre: index out of range");
  const float pitch = patch + gap;
  return {gap + static_cast<float>(index % kChartColumns) * pitch + 0.5f * patch,
          gap + static_cast<float>(index / kChartColumns) * pitch + 0.5f * patch};
}

float value_noise(const NoiseAlbedo& pattern, const Vector2f& uv) {
  float sum = 0.0f, weight = 1.0f, total = 0.0f, scale = 1.0f / pattern.cell;
  for (int octave = 0; octave < pattern.octaves; ++octave) {
    sum += weight * noise_octave(pattern.seed, octave, uv.x() * scale, uv.y() * scale);
    total += weight;
    weight *= 0.5f;
    scale *= 2.0f;
  }
  return sum / total;
}

Vector3f evaluate(const Albedo& pattern, const Vector2f& uv) {
  return std::visit([&](const auto& a) { return evaluate_one(a, uv); }, pattern);
}

void validate(const Albedo& pattern) {
  std::visit(
      [](const auto& a) {
        using A = std::decay_t<decltype(a)>;
        if constexpr (std::is_same_v<A, UniformAlbedo>) {
          check(is_reflectance(a.color), "UniformAlbedo.color (must lie in [0, 1])");
        } else if constexpr (std::is_same_v<A, CheckerAlbedo>) {
          check(is_reflectance(a.first), "CheckerAlbedo.first (must lie in [0, 1])");
          check(is_reflectance(a.second), "CheckerAlbedo.second (must lie in [0, 1])");
          check(a.cell.x() > 0.0f && a.cell.y() > 0.0f, "CheckerAlbedo.cell");
        } else if constexpr (std::is_same_v<A, StripesAlbedo>) {
          check(is_reflectance(a.first), "StripesAlbedo.first (must lie in [0, 1])");
          check(is_reflectance(a.second), "StripesAlbedo.second (must lie in [0, 1])");
          check(a.period > 0.0f, "StripesAlbedo.period");
          check(a.duty >= 0.0f && a.duty <= 1.0f, "StripesAlbedo.duty (must lie in [0, 1])");
        } else if constexpr (std::is_same_v<A, NoiseAlbedo>) {
          check(is_reflectance(a.first), "NoiseAlbedo.first (must lie in [0, 1])");
          check(is_reflectance(a.second), "NoiseAlbedo.second (must lie in [0, 1])");
          check(a.cell > 0.0f, "NoiseAlbedo.cell");
          check(a.octaves >= 1 && a.octaves <= 12, "NoiseAlbedo.octaves (must lie in [1, 12])");
        } else {
          check(a.patch > 0.0f, "ColorChartAlbedo.patch");
          check(a.gap >= 0.0f, "ColorChartAlbedo.gap");
          check(is_reflectance(a.board), "ColorChartAlbedo.board (must lie in [0, 1])");
        }
      },
      pattern);
}

const std::array<ChartPatch, 24>& color_chart_patches() {
  static const std::array<ChartPatch, 24> patches = {{
      {"dark skin", {115, 82, 68}},     {"light skin", {194, 150, 130}},  {"blue sky", {98, 122, 157}},
      {"foliage", {87, 108, 67}},       {"blue flower", {133, 128, 177}}, {"bluish green", {103, 189, 170}},
      {"orange", {214, 126, 44}},       {"purplish blue", {80, 91, 166}}, {"moderate red", {193, 90, 99}},
      {"purple", {94, 60, 108}},        {"yellow green", {157, 188, 64}}, {"orange yellow", {224, 163, 46}},
      {"blue", {56, 61, 150}},          {"green", {70, 148, 73}},         {"red", {175, 54, 60}},
      {"yellow", {231, 199, 31}},       {"magenta", {187, 86, 149}},      {"cyan", {8, 133, 161}},
      {"white 9.5", {243, 243, 242}},   {"neutral 8", {200, 200, 200}},   {"neutral 6.5", {160, 160, 160}},
      {"neutral 5", {122, 122, 121}},   {"neutral 3.5", {85, 85, 85}},    {"black 2", {52, 52, 52}},
  }};
  return patches;
}

Vector3f color_chart_albedo(int index) {
  require(index >= 0 && index < 24, "color_chart_albedo: index out of range");
  // Decoded once: the renderer looks patches up per pixel.
  static const std::array<Vector3f, 24> linear = [] {
    std::array<Vector3f, 24> out;
    for (std::size_t i = 0; i < out.size(); ++i)
      for (int c = 0; c < 3; ++c)
        out[i][c] = srgb_to_linear(static_cast<float>(color_chart_patches()[i].srgb8[static_cast<std::size_t>(c)]) / 255.0f);
    return out;
  }();
  return linear[static_cast<std::size_t>(index)];
}

}  // namespace intrinsic::synth
