#pragma once

#include <stdexcept>
#include <string>

namespace intrinsic {

// Every error the library raises. The message names what is at fault: a file (and line), an
// option field or an argument.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file could not be opened, read or written.
class IoError : public Error {
 public:
  using Error::Error;
};

// A file was read but its content is malformed. The message starts with "file:line: ".
class ParseError : public Error {
 public:
  ParseError(const std::string& file, int line, const std::string& what);
  ParseError(const std::string& file, const std::string& what);
};

// A caller passed a value outside the documented domain (bad option, mismatched sizes).
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// Throws InvalidArgument with `what` unless `condition` holds.
void require(bool condition, const std::string& what);

}  // namespace intrinsic
