#pragma once

// Line-oriented parsing of the small text formats io reads (TUM index files, COLMAP text
// models, pose matrices): line numbers for error messages, whitespace fields, exact numbers.

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

namespace intrinsic::io::detail {

// A text file read line by line. Line numbers are 1-based; a trailing '\r' (CRLF files) is
// dropped.
class TextLines {
 public:
  // Throws IoError naming the file when it cannot be opened.
  explicit TextLines(const std::filesystem::path& path);

  // The next line that is neither blank nor a '#' comment; false at the end of the file.
  bool next_data(std::string& line);
  // The next line as it is (possibly empty); false at the end of the file.
  bool next_raw(std::string& line);

  const std::string& file() const { return file_; }
  int line_number() const { return line_; }
  // Throws ParseError "file:line: what" for the current line.
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::ifstream in_;
  std::string file_;
  int line_ = 0;
};

// Fields of one line separated by spaces or tabs (views into the line).
std::vector<std::string_view> split_fields(std::string_view line);

// The line from the start of `field` (a view into it) to its end, trailing blanks removed:
// the last field of a format whose final entry (a file name) may contain spaces.
std::string_view rest_of_line(std::string_view line, std::string_view field);

// The whole token as a number, or nullopt (no partial matches, no leading '+').
std::optional<double> parse_real(std::string_view token);
template <typename Int>
std::optional<Int> parse_integer(std::string_view token) {
  static_assert(std::is_integral_v<Int>);
  Int value{};
  const char* end = token.data() + token.size();
  const auto [ptr, error] = std::from_chars(token.data(), end, value);
  if (error != std::errc() || ptr != end) return std::nullopt;
  return value;
}

// The fields of the current line of `lines`, with conversions that fail with "file:line: ...".
class LineFields {
 public:
  LineFields(const TextLines& lines, std::string_view line)
      : lines_(lines), line_(line), fields_(split_fields(line)) {}

  std::size_t size() const { return fields_.size(); }
  std::string_view operator[](std::size_t i) const { return fields_[i]; }
  std::string_view rest(std::size_t i) const { return rest_of_line(line_, fields_[i]); }

  // Fails unless there are exactly / at least `count` fields; `format` describes them.
  void expect_count(std::size_t count, std::string_view format) const;
  void expect_at_least(std::size_t count, std::string_view format) const;

  // Field `i` as a finite number / an integer of type Int; `name` names it in the error.
  double real(std::size_t i, std::string_view name) const;
  template <typename Int>
  Int integer(std::size_t i, std::string_view name) const {
    if (const auto value = parse_integer<Int>(fields_[i])) return *value;
    fail_field(i, name, "an integer in range");
  }

  [[noreturn]] void fail(const std::string& what) const { lines_.fail(what); }

 private:
  [[noreturn]] void fail_field(std::size_t i, std::string_view name, std::string_view expected) const;

  const TextLines& lines_;
  std::string_view line_;
  std::vector<std::string_view> fields_;
};

// The shortest decimal text that reads back as exactly `value`.
std::string format_real(double value);
std::string format_real(float value);

}  // namespace intrinsic::io::detail
