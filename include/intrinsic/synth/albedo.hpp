#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <variant>

#include <Eigen/Core>

namespace intrinsic::synth {

// Procedural albedo patterns, evaluated at a surface's uv coordinates (metres, see
// geometry.hpp). All colours are linear RGB reflectances in [0, 1].

struct UniformAlbedo {
  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.5f);
};

// Cells of `cell` metres; `first` where floor(u / cell.x) + floor(v / cell.y) is even.
struct CheckerAlbedo {
  Eigen::Vector3f first = Eigen::Vector3f::Constant(0.8f);
  Eigen::Vector3f second = Eigen::Vector3f::Constant(0.2f);
  Eigen::Vector2f cell = Eigen::Vector2f::Constant(0.5f);
};

// Parallel stripes of `period` metres across the direction at `angle` radians from the u axis
// (angle 0: the colour changes along u). The first `duty` of each period is `first`.
struct StripesAlbedo {
  Eigen::Vector3f first = Eigen::Vector3f::Constant(0.8f);
  Eigen::Vector3f second = Eigen::Vector3f::Constant(0.2f);
  float period = 0.2f;
  float angle = 0.0f;
  float duty = 0.5f;
};

// Fractal value noise: random values on a square lattice of spacing `cell` metres, blended
// with the smoothstep 3s^2 - 2s^3, summed over `octaves` octaves (each half the spacing and half
// the weight of the previous), normalised to [0, 1] and used to mix `first` (0) and `second` (1).
// With one octave the value at a lattice point is that point's random value and, midway along a
// lattice edge, the mean of the edge's two values.
struct NoiseAlbedo {
  Eigen::Vector3f first = Eigen::Vector3f::Constant(0.2f);
  Eigen::Vector3f second = Eigen::Vector3f::Constant(0.8f);
  float cell = 0.25f;
  int octaves = 3;
  std::uint64_t seed = 0;
};

// A 24-patch colour chart (6 columns × 4 rows, ColorChecker order, row 0 = patches 1–6 at small
// v) on a board: patch (row r, column c) covers u in gap + c·(patch+gap) + [0, patch] and
// v in gap + r·(patch+gap) + [0, patch]; the rest of the board is `board`.
struct ColorChartAlbedo {
  float patch = 0.07f;
  float gap = 0.01f;
  Eigen::Vector3f board = Eigen::Vector3f::Constant(0.03f);

  // The board's full size (u, v) in metres.
  Eigen::Vector2f size() const;
  // The patch index (0–23) under uv, if any.
  std::optional<int> patch_at(const Eigen::Vector2f& uv) const;
  // The uv centre of patch `index`.
  Eigen::Vector2f patch_centre(int index) const;
};

using Albedo = std::variant<UniformAlbedo, CheckerAlbedo, StripesAlbedo, NoiseAlbedo, ColorChartAlbedo>;

// The albedo of `pattern` at uv.
Eigen::Vector3f evaluate(const Albedo& pattern, const Eigen::Vector2f& uv);

// Throws InvalidArgument naming the bad field (non-positive sizes, colours outside [0, 1], ...).
void validate(const Albedo& pattern);

struct ChartPatch {
  const char* name;
  std::array<int, 3> srgb8;  // BabelColor average sRGB values of the ColorChecker
};
// The 24 patches in ColorChecker order (1 "dark skin" … 24 "black").
const std::array<ChartPatch, 24>& color_chart_patches();
// Patch `index`'s linear albedo (its sRGB value decoded with the sRGB transfer function).
Eigen::Vector3f color_chart_albedo(int index);

// NoiseAlbedo's mixing weight in [0, 1] at uv.
float value_noise(const NoiseAlbedo& pattern, const Eigen::Vector2f& uv);

}  // namespace intrinsic::synth
