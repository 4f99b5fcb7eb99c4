#include "intrinsic/volume/block_hash.hpp"

#include <bit>

#include "intrinsic/core/error.hpp"

namespace intrinsic::volume {

BlockHash::BlockHash(std::size_t expected_size) {
  rehash(std::bit_ceil(std::max<std::size_t>(16, 2 * expected_size)));
}

std::int32_t BlockHash::insert(std::uint64_t key, std::int32_t value) {
  require(key != kEmptyKey, "BlockHash::insert: the empty key is reserved");
  if (2 * (size_ + 1) > slots_.size()) rehash(2 * slots_.size());
  for (std::uint64_t slot = mix(key) & mask_;; slot = (slot + 1) & mask_) {
    Slot& s = slots_[slot];
    if (s.key == key) return s.value;
    if (s.key == kEmptyKey) {
      s = {key, value};
      ++size_;
      return value;
    }
  }
}

void BlockHash::clear() {
  for (Slot& s : slots_) s = Slot{};
  size_ = 0;
}

void BlockHash::rehash(std::size_t capacity) {
  std::vector<Slot> old(capacity);
  old.swap(slots_);
  mask_ = capacity - 1;
  size_ = 0;
  for (const Slot& s : old)
    if (s.key != kEmptyKey) insert(s.key, s.value);
}

}  // namespace intrinsic::volume
