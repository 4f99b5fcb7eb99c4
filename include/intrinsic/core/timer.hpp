#pragma once

#include <chrono>

namespace intrinsic {

// Elapsed wall time on the steady clock, for the timings that summaries and reports carry.
// Each caller keeps its own unit: seconds_since for seconds, ms_since for milliseconds.
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

inline double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace intrinsic
