#include "text_lines.hpp"

#include <array>
#include <cmath>

#include "intrinsic/core/error.hpp"

namespace intrinsic::io::detail {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }

}  // namespace

TextLines::TextLines(const std::filesystem::path& path) : in_(path), file_(path.string()) {
  if (!in_) throw IoError(file_ + ": cannot open file");
}

bool TextLines::next_raw(std::string& line) {
  if (!std::getline(in_, line)) {
    if (in_.bad()) throw IoError(file_ + ": read error after line " + std::to_string(line_));
    return false;
  }
  ++line_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

bool TextLines::next_data(std::string& line) {
  while (next_raw(line)) {
    std::size_t first = 0;
    while (first < line.size() && is_blank(line[first])) ++first;
    if (first < line.size() && line[first] != '#') return true;
  }
  return false;
}

void TextLines::fail(const std::string& what) const { throw ParseError(file_, line_, what); }

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

std::string_view rest_of_line(std::string_view line, std::string_view field) {
  std::string_view rest = line.substr(static_cast<std::size_t>(field.data() - line.data()));
  while (!rest.empty() && is_blank(rest.back())) rest.remove_suffix(1);
  return rest;
}

std::optional<double> parse_real(std::string_view token) {
  double value = 0.0;
  const char* end = token.data() + token.size();
  const auto [ptr, error] = std::from_chars(token.data(), end, value);
  if (error != std::errc() || ptr != end) return std::nullopt;
  return value;
}

void LineFields::expect_count(std::size_t count, std::string_view format) const {
  if (fields_.size() != count)
    fail("expected " + std::to_string(count) + " fields (" + std::string(format) + "), found " +
         std::to_string(fields_.size()));
}

void LineFields::expect_at_least(std::size_t count, std::string_view format) const {
  if (fields_.size() < count)
    fail("expected at least " + std::to_string(count) + " fields (" + std::string(format) +
         "), found " + std::to_string(fields_.size()));
}

double LineFields::real(std::size_t i, std::string_view name) const {
  const auto value = parse_real(fields_[i]);
  if (!value || !std::isfinite(*value)) fail_field(i, name, "a finite number");
  return *value;
}

void LineFields::fail_field(std::size_t i, std::string_view name, std::string_view expected) const {
  fail(std::string(name) + " must be " + std::string(expected) + ", found '" + std::string(fields_[i]) + "'");
}

namespace {

template <typename Real>
std::string shortest(Real value) {
  std::array<char, 32> buffer{};
  const auto [ptr, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (error != std::errc()) throw Error("format_real: cannot format a number");
  return std::string(buffer.data(), ptr);
}

}  // namespace

std::string format_real(double value) { return shortest(value); }
std::string format_real(float value) { return shortest(value); }

}  // namespace intrinsic::io::detail
