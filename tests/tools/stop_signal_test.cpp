// The tools that write an output folder (intrinsic-synth, intrinsic-rgbd, intrinsic-collection),
// stopped by a real signal partway: the exit status names the signal, and the folder they ran in
// is as it was before, with no output folder, no hidden staging folder and no temporary left.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace intrinsic {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) files.push_back(fs::relative(entry.path(), dir).string());
  std::sort(files.begin(), files.end());
  return files;
}

// The hidden staging folder ".out.partial-PID" of output folder `out` in `dir`, or "" when none.
fs::path staging_folder(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().starts_with(".out.partial-")) return entry.path();
  return {};
}

std::size_t files_under(const fs::path& dir) {
  std::error_code error;  // the folder may go away while it is listed
  std::size_t count = 0;
  for (auto it = fs::recursive_directory_iterator(dir, error); !error && it != fs::recursive_directory_iterator();
       it.increment(error))
    count += it->is_regular_file(error);
  return count;
}

// Runs `tool arguments... -o out` in `dir`; once its staging folder holds `files` files, waits
// `then` more and sends `signal`. Returns the wait status.
int run_and_stop(const fs::path& dir, const char* tool, std::vector<std::string> arguments, std::size_t files,
                 std::chrono::milliseconds then, int signal) {
  const pid_t child = ::fork();
  if (child == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr)) ::_exit(126);
    std::vector<char*> argv{const_cast<char*>(tool)};
    for (std::string& argument : arguments) argv.push_back(argument.data());
    argv.push_back(nullptr);
    ::execv(tool, argv.data());
    ::_exit(127);
  }
  const auto started = std::chrono::steady_clock::now();
  for (;;) {
    const fs::path staging = staging_folder(dir);
    if (!staging.empty() && files_under(staging) >= files) break;
    int status = 0;
    if (::waitpid(child, &status, WNOHANG) == child) return status;  // ended before the signal
    if (std::chrono::steady_clock::now() - started > std::chrono::seconds(60)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::this_thread::sleep_for(then);
  ::kill(child, signal);
  int status = 0;
  ::waitpid(child, &status, 0);
  return status;
}

void expect_stopped_cleanly(int status, int signal, const std::vector<std::string>& before, const fs::path& dir) {
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before the signal, status " << status;
  EXPECT_EQ(WTERMSIG(status), signal);
  const std::vector<std::string> after = listing(dir);
  EXPECT_EQ(after, before) << "the run left files behind";
}

TEST(StopSignal, SynthLeavesNoStagingFolder) {
  const test::TempDir dir;
  const std::vector<std::string> before = listing(dir.path());
  // 60 frames of 160x120 take seconds; the signal comes after 4 files.
  const int status = run_and_stop(dir.path(), INTRINSIC_SYNTH_TOOL,
                                  {"--threads", "1", "rgbd", "-o", "out", "--frames", "60", "--size", "160x120"}, 4,
                                  std::chrono::milliseconds(0), SIGINT);
  expect_stopped_cleanly(status, SIGINT, before, dir.path());
}

TEST(StopSignal, RgbdAndCollectionLeaveNoStagingFolder) {
  const test::TempDir inputs;
  const test::ToolRun seq = test::run_tool(
      INTRINSIC_SYNTH_TOOL, "--threads 1 rgbd -o " + (inputs / "seq").string() + " --frames 30 --size 160x120", inputs);
  ASSERT_EQ(seq.status, 0) << seq.err;
  const test::ToolRun col = test::run_tool(
      INTRINSIC_SYNTH_TOOL, "--threads 1 collection -o " + (inputs / "col").string() + " --views 4 --size 96x72",
      inputs);
  ASSERT_EQ(col.status, 0) << col.err;

  const test::TempDir dir;
  const std::vector<std::string> before = listing(dir.path());
  const std::string seq_path = (inputs / "seq").string();
  int status = run_and_stop(dir.path(), INTRINSIC_RGBD_TOOL, {seq_path, "-o", "out", "--threads", "1"}, 0,
                            std::chrono::milliseconds(300), SIGTERM);
  expect_stopped_cleanly(status, SIGTERM, before, dir.path());

  const std::string model = (inputs / "col" / "sparse").string(), images = (inputs / "col" / "images").string();
  status = run_and_stop(dir.path(), INTRINSIC_COLLECTION_TOOL,
                        {"--model", model, "--images", images, "-o", "out", "--threads", "1"}, 0,
                        std::chrono::milliseconds(300), SIGHUP);
  expect_stopped_cleanly(status, SIGHUP, before, dir.path());
}

}  // namespace
}  // namespace intrinsic
