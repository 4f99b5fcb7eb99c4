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

// The external test data folder, which the repository does not ship: the environment variable
// INTRINSIC_TEST_DATA when set and not empty, else the folder configured with
// -DINTRINSIC_TEST_DATA=DIR (or its former name, -DINTRINSIC_SHARED_DATA_DIR=DIR); nullopt when
// neither is given. The folder need not exist.
std::optional<std::filesystem::path> test_data_dir();

// One external data set: the folder `<test_data_dir()>/<name>` when it exists. A test that needs
// it skips, saying what is missing and how to provide it, when it does not:
//
//   const test::TestData data("synth-room");
//   if (!data) GTEST_SKIP() << data.missing();
//   const RgbdSequence sequence = RgbdSequence::open(*data);
class TestData {
 public:
  explicit TestData(const std::string& name);
  explicit operator bool() const { return path_.has_value(); }
  const std::filesystem::path& operator*() const { return *path_; }
  // Why the set is absent and how to provide it ("" when present).
  const std::string& missing() const { return missing_; }

 private:
  std::optional<std::filesystem::path> path_;
  std::string missing_;
};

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
