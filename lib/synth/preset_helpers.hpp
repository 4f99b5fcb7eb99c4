#pragma once

// Helpers shared by the scene presets (not installed).

#include <algorithm>

#include <Eigen/Core>

#include "intrinsic/synth/random.hpp"

namespace intrinsic::synth::detail {

inline float uniform(Random& random, double lo, double hi) { return static_cast<float>(random.uniform(lo, hi)); }

// `color` with each channel moved by up to ±amount, kept in [0, 1].
inline Eigen::Vector3f jitter(Random& random, const Eigen::Vector3f& color, double amount) {
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) out[c] = std::clamp(color[c] + uniform(random, -amount, amount), 0.0f, 1.0f);
  return out;
}

// A point `local` (x, y in the object's frame) of an object at `centre` turned by `yaw`.
inline Eigen::Vector3f place(const Eigen::Vector3f& centre, float yaw, const Eigen::Vector3f& local) {
  return centre + Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) * local;
}

}  // namespace intrinsic::synth::detail
