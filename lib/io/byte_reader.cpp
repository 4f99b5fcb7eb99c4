#include "byte_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include "intrinsic/core/error.hpp"

namespace intrinsic::io::detail {

ByteReader::ByteReader(const std::filesystem::path& path) : file_(path.string()) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(file_ + ": cannot open file");
  bytes_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(file_ + ": read error");
}

std::uint64_t ByteReader::count() {
  if (remaining() < sizeof(std::uint64_t)) throw ParseError(file_, "truncated: no record count");
  return take<std::uint64_t>();
}

double ByteReader::take_finite(const char* name) {
  const double value = take<double>();
  if (!std::isfinite(value)) fail(std::string(name) + " is not finite");
  return value;
}

std::string ByteReader::take_string() {
  const auto begin = bytes_.begin() + static_cast<std::ptrdiff_t>(offset_);
  const auto end = std::find(begin, bytes_.end(), '\0');
  if (end == bytes_.end()) fail("truncated: unterminated string");
  std::string text(begin, end);
  offset_ += text.size() + 1;
  return text;
}

void ByteReader::expect_items(std::uint64_t count, std::size_t item_size, const char* what) const {
  if (count > remaining() / item_size)
    fail("truncated: " + std::to_string(count) + " " + what + " do not fit in the remaining " +
         std::to_string(remaining()) + " bytes");
}

void ByteReader::expect_end() const {
  if (remaining() != 0) throw ParseError(file_, std::to_string(remaining()) + " bytes after the last record");
}

void ByteReader::fail(const std::string& what) const {
  throw ParseError(file_, label_.empty() ? what : label_ + ": " + what);
}

}  // namespace intrinsic::io::detail
