#include "intrinsic/io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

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

// A real signal in the middle of a write, in a child process whose handler does what the
// tools' does: the partial temporary is gone, the target was never made.
TEST(RemoveWritesInProgress, ASignalMidWriteLeavesNoFile) {
  test::TempDir dir;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGTERM, [](int) {
      remove_writes_in_progress();
      ::_exit(3);
    });
    write_atomically(dir / "image.exr", [](const fs::path& temporary) {
      std::ofstream(temporary) << "half of a file";
      std::raise(SIGTERM);
    });
    ::_exit(0);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);  // the handler ran
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 0);
}

}  // namespace
}  // namespace intrinsic::io
