#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

#include "intrinsic/core/random.hpp"

namespace intrinsic::synth {

// Counter-based hashing (SplitMix64 steps, core/random.hpp): every random value the renderer
// and the scene presets use is a pure function of a seed and counters, so results never depend
// on the order in which threads draw them. Uniform doubles come from to_unit (core/random.hpp).
constexpr std::uint64_t hash64(std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0,
                               std::uint64_t d = 0) {
  return splitmix64(splitmix64(splitmix64(splitmix64(a) ^ b) ^ c) ^ d);
}

// A sequential generator for building scenes: draw i of a generator with seed s is
// to_unit(hash64(s, i)).
class Random {
 public:
  explicit Random(std::uint64_t seed) : seed_(seed) {}

  std::uint64_t next_u64() { return hash64(seed_, counter_++); }
  double uniform() { return to_unit(next_u64()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // An integer in [lo, hi], both included.
  int integer(int lo, int hi) {
    return lo + static_cast<int>(uniform() * static_cast<double>(hi - lo + 1));
  }
  // Standard normal (Box–Muller).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  // A generator for a named sub-stream, independent of how much this one has drawn.
  Random fork(std::uint64_t stream) const { return Random(hash64(seed_, 0xf0f0f0f0ULL, stream)); }

 private:
  std::uint64_t seed_;
  std::uint64_t counter_ = 0;
};

}  // namespace intrinsic::synth
