#include "intrinsic/core/error.hpp"

namespace intrinsic {

ParseError::ParseError(const std::string& file, int line, const std::string& what)
    : Error(file + ":" + std::to_string(line) + ": " + what) {}

ParseError::ParseError(const std::string& file, const std::string& what)
    : Error(file + ": " + what) {}

void require(bool condition, const std::string& what) {
  if (!condition) throw InvalidArgument(what);
}

}  // namespace intrinsic
