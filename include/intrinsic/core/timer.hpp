#pragma once

#include <chrono>

namespace intrinsic {

// Elapsed wall time on the steady clock in seconds, the unit of every summary's times.
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace intrinsic
