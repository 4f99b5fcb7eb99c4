#include "intrinsic/io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "intrinsic/core/error.hpp"

namespace intrinsic::io {
namespace {

std::atomic<unsigned> g_counter{0};

// The temporaries being written, for remove_writes_in_progress: fixed storage, as a signal
// handler may read it at any moment. A slot is kFree, kFilling (its path being copied) or kLive.
// More writes at once than slots, or a longer path, go untracked.
enum SlotState : int { kFree, kFilling, kLive };
struct InProgress {
  std::atomic<int> state{kFree};
  char path[4096];
};
InProgress g_in_progress[32];

// Tracks `path` while it lives.
class TrackedTemporary {
 public:
  explicit TrackedTemporary(const std::string& path) {
    if (path.size() >= sizeof(InProgress::path)) return;
    for (InProgress& slot : g_in_progress) {
      int expected = kFree;
      if (!slot.state.compare_exchange_strong(expected, kFilling)) continue;
      path.copy(slot.path, path.size());
      slot.path[path.size()] = '\0';
      slot.state.store(kLive);
      slot_ = &slot;
      return;
    }
  }
  ~TrackedTemporary() {
    if (slot_) slot_->state.store(kFree);
  }
  TrackedTemporary(const TrackedTemporary&) = delete;
  TrackedTemporary& operator=(const TrackedTemporary&) = delete;

 private:
  InProgress* slot_ = nullptr;
};

}  // namespace

void remove_writes_in_progress() noexcept {
  for (InProgress& slot : g_in_progress)
    if (slot.state.load() == kLive) ::unlink(slot.path);
}

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& temporary)>& write) {
  namespace fs = std::filesystem;
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw IoError(folder.string() + ": cannot create folder: " + error.message());
  // Hidden, unique per process and call, and with the target's extension.
  const fs::path temporary =
      folder / ("." + target.stem().string() + ".tmp" + std::to_string(::getpid()) + "-" +
                std::to_string(g_counter++) + target.extension().string());
  const TrackedTemporary tracked(temporary.string());
  try {
    write(temporary);
  } catch (...) {
    fs::remove(temporary, error);
    throw;
  }
  fs::rename(temporary, target, error);
  if (error) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw IoError(target.string() + ": cannot replace file: " + error.message());
  }
}

void write_text_atomically(const std::filesystem::path& path, std::string_view text) {
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    errno = 0;
    std::ofstream out(temporary, std::ios::binary);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    // errno says why ("No space left on device", "File too large").
    if (!out)
      throw IoError(path.string() + ": cannot write file" + (errno != 0 ? std::string(": ") + std::strerror(errno) : ""));
  });
}

}  // namespace intrinsic::io
