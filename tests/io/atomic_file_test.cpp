#include "intrinsic/io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "intrinsic/core/error.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(WriteTextAtomically, WritesTheBytesAsGivenAndLeavesNoTemporary) {
  test::TempDir dir;
  const std::string text = "{\n \"a\": 1\r\n}\n";
  write_text_atomically(dir / "sub" / "report.json", text);  // creates the missing folder
  EXPECT_EQ(read_bytes(dir / "sub" / "report.json"), text);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "sub"), fs::directory_iterator()), 1);
}

TEST(WriteTextAtomically, ReplacesAnExistingFile) {
  test::TempDir dir;
  write_text_atomically(dir / "a.txt", "a longer first text\n");
  write_text_atomically(dir / "a.txt", "b\n");
  EXPECT_EQ(read_bytes(dir / "a.txt"), "b\n");
}

TEST(WriteTextAtomically, ThrowsIoErrorWhenTheFolderCannotBeMade) {
  test::TempDir dir;
  write_text_atomically(dir / "file", "x");
  EXPECT_THROW(write_text_atomically(dir / "file" / "inside.txt", "y"), IoError);  // a file, not a folder
}

}  // namespace
}  // namespace intrinsic::io
