#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/core/random.hpp"

namespace intrinsic::volume {

// A spatial hash from block coordinates to block indices: open addressing with linear probing
// over one array of slots (key, value), capacity a power of two kept at most half full.
// Lookups are read-only and may run on many threads at once; inserts are serial.
class BlockHash {
 public:
  // Block coordinates must lie in [-kCoordinateLimit, kCoordinateLimit) on each axis; they are
  // packed into 21 bits each (with 1 cm voxels that is +-84 km).
  static constexpr int kCoordinateLimit = 1 << 20;
  static constexpr std::uint64_t kEmptyKey = ~std::uint64_t{0};
  // Bytes of one slot (key and value, padded).
  static constexpr std::size_t kSlotBytes = 16;

  explicit BlockHash(std::size_t expected_size = 1024);

  static bool in_range(const Eigen::Vector3i& block) {
    // Offset by the limit, each coordinate must be below 2 * limit, a power of two: one test of
    // the three's bitwise or (this runs for every ray-cast sample).
    const auto offset = [](int v) { return static_cast<std::uint32_t>(v) + std::uint32_t{kCoordinateLimit}; };
    return (offset(block.x()) | offset(block.y()) | offset(block.z())) < 2u * kCoordinateLimit;
  }
  static std::uint64_t pack(const Eigen::Vector3i& block) {
    return (static_cast<std::uint64_t>(block.x() + kCoordinateLimit) << 42) |
           (static_cast<std::uint64_t>(block.y() + kCoordinateLimit) << 21) |
           static_cast<std::uint64_t>(block.z() + kCoordinateLimit);
  }
  static Eigen::Vector3i unpack(std::uint64_t key) {
    constexpr std::uint64_t kMask = (std::uint64_t{1} << 21) - 1;
    return {static_cast<int>((key >> 42) & kMask) - kCoordinateLimit,
            static_cast<int>((key >> 21) & kMask) - kCoordinateLimit,
            static_cast<int>(key & kMask) - kCoordinateLimit};
  }

  // The value stored for `key`, or -1.
  std::int32_t find(std::uint64_t key) const {
    for (std::uint64_t slot = mix(key) & mask_;; slot = (slot + 1) & mask_) {
      const Slot& s = slots_[slot];
      if (s.key == key) return s.value;
      if (s.key == kEmptyKey) return -1;
    }
  }

  // Stores key -> value unless the key is present; returns the value now stored for the key.
  std::int32_t insert(std::uint64_t key, std::int32_t value);

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return slots_.size(); }
  std::size_t memory_bytes() const { return slots_.size() * sizeof(Slot); }
  void clear();

 private:
  struct Slot {
    std::uint64_t key = kEmptyKey;
    std::int32_t value = -1;
  };

  // The SplitMix64 finaliser: packed neighbours differ in few bits, so they need mixing.
  static std::uint64_t mix(std::uint64_t x) { return splitmix64_finalise(x); }
  void rehash(std::size_t capacity);
  static_assert(sizeof(Slot) == kSlotBytes);

  std::vector<Slot> slots_;
  std::uint64_t mask_ = 0;
  std::size_t size_ = 0;
};

}  // namespace intrinsic::volume
