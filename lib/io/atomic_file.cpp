#include "intrinsic/io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <string>
#include <system_error>

#include "intrinsic/core/error.hpp"

namespace intrinsic::io {
namespace {

std::atomic<unsigned> g_counter{0};

}  // namespace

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
    std::ofstream out(temporary, std::ios::binary);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) throw IoError(path.string() + ": cannot write file");
  });
}

}  // namespace intrinsic::io
