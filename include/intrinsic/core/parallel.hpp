#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

namespace intrinsic {

// The number of threads parallel_for uses; 0 (the default) means all cores.
void set_thread_count(int threads);
// The effective count (>= 1).
int thread_count();

// Sets the thread count for the lifetime of the object and restores the previous one after.
class ScopedThreadCount {
 public:
  explicit ScopedThreadCount(int threads);
  ~ScopedThreadCount();
  ScopedThreadCount(const ScopedThreadCount&) = delete;
  ScopedThreadCount& operator=(const ScopedThreadCount&) = delete;

 private:
  int previous_;
};

// Splits [0, n) into consecutive chunks of `grain` items (0: n/64, at least 1) and calls
// body(begin, end) for each, on up to thread_count() threads. The chunks depend on n and
// grain only, never on the thread count. Calls made from inside a body run serially. The
// first exception a body throws is rethrown on the calling thread.
void parallel_for(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body,
                  std::int64_t grain = 0);

// The chunk size parallel_for uses for `n` items and `grain`.
std::int64_t chunk_size(std::int64_t n, std::int64_t grain);

// A reduction that gives bit-identical results for any thread count: per-chunk partials
// (body(begin, end) -> T) are combined in chunk order.
template <typename T, typename Body, typename Combine>
T parallel_reduce(std::int64_t n, T identity, Body&& body, Combine&& combine, std::int64_t grain = 0) {
  const std::int64_t chunk = chunk_size(n, grain);
  const std::int64_t chunks = n > 0 ? (n + chunk - 1) / chunk : 0;
  std::vector<T> partial(static_cast<std::size_t>(chunks), identity);
  parallel_for(
      chunks,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k)
          partial[static_cast<std::size_t>(k)] = body(k * chunk, std::min(n, (k + 1) * chunk));
      },
      1);
  T result = identity;
  for (const T& p : partial) result = combine(result, p);
  return result;
}

}  // namespace intrinsic
