// Vectors of N lanes for the library's hot kernels (GCC's vector extensions), and the switch
// between the baseline instruction set and AVX2. An implementation detail of lib/.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>

namespace intrinsic::detail {

// 4 float lanes fill an SSE2 register, the baseline of x86-64; 8 an AVX2 register. Comparisons give
// lane masks of -1 / 0. A kernel is written once as an always-inlined template over N and
// instantiated in two functions, one compiled for the baseline and one for AVX2 (marked
// INTRINSIC_TARGET_AVX2, so that nothing else in the program needs AVX2), and the caller picks
// one with use_avx2(); helpers are always inlined too, so that they are compiled for their
// caller's instruction set. Elsewhere than on x86-64 the AVX2 instance is a plain function that
// use_avx2() never picks.
#if defined(__x86_64__)
#define INTRINSIC_TARGET_AVX2 [[gnu::target("avx2")]]
#else
#define INTRINSIC_TARGET_AVX2
#endif

// N lanes of each type (2 or 4 doubles fill the two registers).
template <int N>
struct Lanes {
  // (typedefs: GCC drops the attribute from alias declarations of a dependent size)
  typedef float Floats __attribute__((vector_size(N * sizeof(float))));
  typedef double Doubles __attribute__((vector_size(N * sizeof(double))));
  typedef std::int32_t Ints __attribute__((vector_size(N * sizeof(std::int32_t))));
  typedef std::int16_t Shorts __attribute__((vector_size(N * sizeof(std::int16_t))));
  typedef std::uint8_t Bytes __attribute__((vector_size(N)));
};

// out = (0, 1, ..., N - 1). (Vectors are returned through references: a 32-byte vector returned
// by value from a function compiled for the baseline would change the ABI.)
template <typename Floats>
[[gnu::always_inline]] inline void lane_indices(Floats& out) {
  for (int k = 0; k < static_cast<int>(sizeof(Floats) / sizeof(float)); ++k) out[k] = static_cast<float>(k);
}

// floor_to_int, lane by lane.
template <typename Floats, typename Ints>
[[gnu::always_inline]] inline void floor_lanes(const Floats& x, Ints& out) {
  const Ints truncated = __builtin_convertvector(x, Ints);
  out = truncated + (__builtin_convertvector(truncated, Floats) > x);  // -1 where truncation rounded up
}

// Whether kernels run 8 lanes with AVX2: where the CPU has it, unless the environment sets
// INTRINSIC_BASELINE_ISA (ctest runs the kernels' tests on both paths). Kernels whose lanes
// are independent give the same bits on both; sums over lanes (ICP's normal equations) differ
// by their rounding.
// While a ScopedBaselineIsa lives, use_avx2() answers false: tests compare the two paths in one
// process with it.
inline std::atomic<bool>& baseline_forced() {
  static std::atomic<bool> forced{false};
  return forced;
}
inline bool use_avx2() {
#if defined(__x86_64__)
  static const bool avx2 = __builtin_cpu_supports("avx2") && std::getenv("INTRINSIC_BASELINE_ISA") == nullptr;
  return avx2 && !baseline_forced().load(std::memory_order_relaxed);
#else
  return false;
#endif
}
struct ScopedBaselineIsa {
  ScopedBaselineIsa() { baseline_forced() = true; }
  ~ScopedBaselineIsa() { baseline_forced() = false; }
  ScopedBaselineIsa(const ScopedBaselineIsa&) = delete;
  ScopedBaselineIsa& operator=(const ScopedBaselineIsa&) = delete;
};

}  // namespace intrinsic::detail
