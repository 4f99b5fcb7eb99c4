#pragma once

// Helpers of the strokes module's parallel loops (not installed).

#include <chrono>
#include <cstdint>
#include <vector>

#include "intrinsic/core/parallel.hpp"

namespace intrinsic::strokes::detail {

// Runs body(begin, end, out) over [0, n) on parallel_for's chunks, each chunk appending to a
// list of its own, and returns the lists concatenated in chunk order: the same sequence for any
// thread count, as long as each chunk's output depends on its range alone.
template <typename T, typename Body>
std::vector<T> gather(std::int64_t n, std::int64_t grain, Body&& body) {
  const std::int64_t chunk = chunk_size(n, grain);
  const std::int64_t chunks = n > 0 ? (n + chunk - 1) / chunk : 0;
  std::vector<std::vector<T>> parts(static_cast<std::size_t>(chunks));
  parallel_for(
      n, [&](std::int64_t begin, std::int64_t end) { body(begin, end, parts[static_cast<std::size_t>(begin / chunk)]); },
      grain);
  std::size_t total = 0;
  for (const std::vector<T>& part : parts) total += part.size();
  std::vector<T> out;
  out.reserve(total);
  for (const std::vector<T>& part : parts) out.insert(out.end(), part.begin(), part.end());
  return out;
}

using Clock = std::chrono::steady_clock;

}  // namespace intrinsic::strokes::detail
