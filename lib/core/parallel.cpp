#include "intrinsic/core/parallel.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>

namespace intrinsic {
namespace {

std::atomic<int> g_requested_threads{0};

}  // namespace

void set_thread_count(int threads) { g_requested_threads = std::max(0, threads); }

int thread_count() {
  const int requested = g_requested_threads;
  return requested > 0 ? requested : std::max(1, omp_get_num_procs());
}

ScopedThreadCount::ScopedThreadCount(int threads) : previous_(g_requested_threads) {
  set_thread_count(threads);
}

ScopedThreadCount::~ScopedThreadCount() { g_requested_threads = previous_; }

std::int64_t chunk_size(std::int64_t n, std::int64_t grain) {
  return grain > 0 ? grain : std::max<std::int64_t>(1, n / 64);
}

void parallel_for(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body,
                  std::int64_t grain) {
  if (n <= 0) return;
  const std::int64_t chunk = chunk_size(n, grain);
  const std::int64_t chunks = (n + chunk - 1) / chunk;
  const int threads = static_cast<int>(std::min<std::int64_t>(thread_count(), chunks));
  if (threads <= 1 || omp_in_parallel()) {
    for (std::int64_t k = 0; k < chunks; ++k) body(k * chunk, std::min(n, (k + 1) * chunk));
    return;
  }
  std::exception_ptr error;
  std::mutex error_mutex;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::int64_t k = 0; k < chunks; ++k) {
    try {
      body(k * chunk, std::min(n, (k + 1) * chunk));
    } catch (...) {
      std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace intrinsic
