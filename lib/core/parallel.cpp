#include "intrinsic/core/parallel.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>

namespace intrinsic {
namespace {

std::atomic<int> g_requested_threads{0};

// True on a thread while it runs a parallel_for body, so that nested calls run serially.
thread_local bool t_inside_body = false;

struct BodyScope {
  bool previous = t_inside_body;
  BodyScope() { t_inside_body = true; }
  ~BodyScope() { t_inside_body = previous; }
  BodyScope(const BodyScope&) = delete;
  BodyScope& operator=(const BodyScope&) = delete;
};

// One task arena per thread count, created on first use and kept: creating an arena starts
// its worker threads.
tbb::task_arena& arena_for(int threads) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  const std::lock_guard lock(mutex);
  std::unique_ptr<tbb::task_arena>& arena = arenas[threads];
  if (!arena) arena = std::make_unique<tbb::task_arena>(threads);
  return *arena;
}

}  // namespace

void set_thread_count(int threads) { g_requested_threads = std::max(0, threads); }

int thread_count() {
  const int requested = g_requested_threads;
  return requested > 0 ? requested : std::max(1, tbb::info::default_concurrency());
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
  auto run_chunks = [&](std::int64_t first, std::int64_t last) {
    const BodyScope scope;
    for (std::int64_t k = first; k < last; ++k) body(k * chunk, std::min(n, (k + 1) * chunk));
  };
  if (threads <= 1 || t_inside_body) {
    run_chunks(0, chunks);
    return;
  }
  // Work stealing over single chunks: a worker that the OS has descheduled holds up at most
  // the chunk it took, and idle workers sleep rather than spin against other processes. The
  // first exception a body throws is rethrown here by TBB.
  arena_for(threads).execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::int64_t>(0, chunks, 1),
        [&](const tbb::blocked_range<std::int64_t>& range) { run_chunks(range.begin(), range.end()); },
        tbb::simple_partitioner());
  });
}

}  // namespace intrinsic
