#pragma once

#include <cstring>
#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "intrinsic/core/image.hpp"

namespace intrinsic::test {

// A fresh empty directory under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The folder `../shared/data/<name>` beside the source tree, if it exists. Tests that use it
// call GTEST_SKIP() when it is absent.
std::optional<std::filesystem::path> shared_data(const std::string& name);

// Writes `text` to `path` (creating parent folders).
void write_text(const std::filesystem::path& path, const std::string& text);

// The whole content of a file ("" when it cannot be read).
std::string read_text(const std::filesystem::path& path);

// A finished run of a command-line tool: exit status (as std::system returns it), stdout, stderr.
struct ToolRun {
  int status = 0;
  std::string out;
  std::string err;
};

// Runs `tool arguments` through the shell, capturing its output in files under `dir`.
ToolRun run_tool(const std::string& tool, const std::string& arguments, const TempDir& dir);

// Whether two images have the same shape and the same bits in every channel (empty images, whose
// data() is null, compare by shape alone).
template <typename T>
bool bit_identical(const Image<T>& a, const Image<T>& b) {
  return a.same_shape(b) && (a.size() == 0 || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Largest absolute element-wise difference of two same-shaped images.
double max_abs_difference(const ImageF& a, const ImageF& b);

}  // namespace intrinsic::test
