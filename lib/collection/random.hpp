#pragma once

#include <cstdint>

#include "intrinsic/core/random.hpp"

namespace intrinsic::collection::detail {

// A seed for stream `index` of a run seeded with `seed` (SplitMix64, core/random.hpp).
inline std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t index) {
  SplitMix64 mix(seed ^ (index * 0xD1B54A32D192ED03ull));
  return mix.next();
}

}  // namespace intrinsic::collection::detail
