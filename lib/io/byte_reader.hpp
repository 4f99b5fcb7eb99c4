#pragma once

// Little-endian binary files of counted records (COLMAP's .bin models, fused.ply.vis), read
// whole and front to back; errors name the file and the record being read.

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace intrinsic::io::detail {

static_assert(std::endian::native == std::endian::little, "the binary readers assume a little-endian host");

class ByteReader {
 public:
  // Throws IoError naming the file when it cannot be read.
  explicit ByteReader(const std::filesystem::path& path);

  // The uint64 record count at the start of the file (ParseError when the file is shorter).
  std::uint64_t count();
  // Names the record that errors refer to from now on, e.g. "record 3".
  void begin_record(std::string label) { label_ = std::move(label); }

  template <typename T>
  T take() {
    if (remaining() < sizeof(T)) fail("truncated");
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  double take_finite(const char* name);
  std::string take_string();  // NUL-terminated
  // Fails unless `count` items of `item_size` bytes remain (guards allocations on corrupt counts).
  void expect_items(std::uint64_t count, std::size_t item_size, const char* what) const;
  void expect_end() const;  // fails when bytes follow the last record

  // Throws ParseError "file: label: what".
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::size_t remaining() const { return bytes_.size() - offset_; }

  std::string file_;
  std::vector<char> bytes_;
  std::size_t offset_ = 0;
  std::string label_;
};

}  // namespace intrinsic::io::detail
