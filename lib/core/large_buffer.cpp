#include "intrinsic/core/large_buffer.hpp"

#include <cstdint>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace intrinsic::detail {

namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;

#if defined(__linux__)
std::size_t mapped_length(std::size_t bytes) {
  static const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  return (bytes + page - 1) / page * page;
}
#endif

}  // namespace

void* allocate_large(std::size_t bytes, std::size_t alignment) {
#if defined(__linux__)
  if (bytes >= kHugePage) {
    // Map one huge page more than needed and keep the part that starts on a huge-page boundary,
    // so that every whole 2 MiB of the array can be one huge page.
    const std::size_t length = mapped_length(bytes);
    void* mapped = mmap(nullptr, length + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mapped == MAP_FAILED) throw std::bad_alloc();
    const std::uintptr_t base = reinterpret_cast<std::uintptr_t>(mapped);
    const std::uintptr_t start = (base + kHugePage - 1) / kHugePage * kHugePage;
    if (start > base) munmap(mapped, start - base);
    const std::uintptr_t end = base + length + kHugePage;
    if (end > start + length) munmap(reinterpret_cast<void*>(start + length), end - (start + length));
    madvise(reinterpret_cast<void*>(start), length, MADV_HUGEPAGE);  // advice only: ignored where THP is off
    return reinterpret_cast<void*>(start);
  }
#endif
  return ::operator new(bytes, std::align_val_t{alignment});
}

void deallocate_large(void* pointer, std::size_t bytes, std::size_t alignment) noexcept {
#if defined(__linux__)
  if (bytes >= kHugePage) {
    munmap(pointer, mapped_length(bytes));
    return;
  }
#endif
  ::operator delete(pointer, std::align_val_t{alignment});
}

}  // namespace intrinsic::detail
