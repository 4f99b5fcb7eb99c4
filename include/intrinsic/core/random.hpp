#pragma once

#include <cstdint>

namespace intrinsic {

// SplitMix64 (Steele, Lea and Flood 2014): a small, fast generator whose sequence is the same
// on every platform, so seeded sampling is reproducible bit for bit. std::*_distribution is
// avoided because its output differs between standard libraries.

// The generator's state increment (2^64 / golden ratio).
inline constexpr std::uint64_t kSplitMix64Increment = 0x9E3779B97F4A7C15ull;

// SplitMix64's finaliser: a bijective mix of the 64 bits of z.
constexpr std::uint64_t splitmix64_finalise(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// One step as a pure function (counter-based hashing): SplitMix64(x).next().
constexpr std::uint64_t splitmix64(std::uint64_t x) { return splitmix64_finalise(x + kSplitMix64Increment); }

// A uniform double in [0, 1) from the top 53 bits of h.
constexpr double to_unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// The sequential generator: from seed 0 its first outputs are 0xE220A8397B1DCDAF,
// 0x6E789E6AA1B965F4, 0x06C45D188009454F.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return splitmix64_finalise(state_ += kSplitMix64Increment); }
  // Uniform in [0, 1).
  double uniform() { return to_unit(next()); }

 private:
  std::uint64_t state_;
};

}  // namespace intrinsic
