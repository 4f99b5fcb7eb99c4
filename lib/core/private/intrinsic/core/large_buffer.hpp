#pragma once

#include <cstddef>
#include <vector>

namespace intrinsic {

// Storage for large arrays (2 MiB and more) in memory advised for transparent huge pages, where
// the kernel gives them on request (Linux with THP in "madvise" mode, as on this project's
// machines; elsewhere the advice is ignored and ordinary pages are used), because a first
// touch of freshly mapped memory costs a page fault per page (docs/design-notes.md).
// Smaller arrays come from operator new.
namespace detail {
void* allocate_large(std::size_t bytes, std::size_t alignment);
void deallocate_large(void* pointer, std::size_t bytes, std::size_t alignment) noexcept;
}  // namespace detail

template <typename T>
struct LargeBufferAllocator {
  using value_type = T;
  LargeBufferAllocator() = default;
  template <typename U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(detail::allocate_large(n * sizeof(T), alignof(T))); }
  void deallocate(T* pointer, std::size_t n) noexcept { detail::deallocate_large(pointer, n * sizeof(T), alignof(T)); }
  friend bool operator==(const LargeBufferAllocator&, const LargeBufferAllocator&) { return true; }
};

template <typename T>
using LargeVector = std::vector<T, LargeBufferAllocator<T>>;

}  // namespace intrinsic
