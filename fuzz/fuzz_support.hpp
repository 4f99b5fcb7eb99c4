#pragma once

// Shared by the fuzz targets: the contract they check, a scratch folder of the process's own
// for the files the readers take, and the archive format of the targets whose readers take a
// folder of several files.

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <typeinfo>
#include <vector>

#include "intrinsic/core/error.hpp"

namespace intrinsic::fuzz {

namespace fs = std::filesystem;

// A broken contract: reported on stderr, then abort(), which libFuzzer and ctest both see as
// a crash of this input.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz contract broken: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline void check(bool condition, const std::string& what) {
  if (!condition) fail(what);
}

// The contract of every reader: it returns a value or throws an intrinsic::Error. Returns the
// value, or nullopt for an Error; any other exception breaks the contract.
template <typename Read>
auto parse(Read&& read) -> std::optional<decltype(read())> {
  try {
    return read();
  } catch (const Error&) {
    return std::nullopt;
  } catch (const std::exception& e) {
    fail(std::string("a reader threw ") + typeid(e).name() + " (not an intrinsic::Error): " + e.what());
  } catch (...) {
    fail("a reader threw something that is not a std::exception");
  }
}

// An invariant of a parsed value that a library check states, e.g. mesh.validate().
template <typename Validate>
void expect_valid(Validate&& validate, const char* what) {
  try {
    validate();
  } catch (const std::exception& e) {
    fail(std::string(what) + " rejects what the reader returned: " + e.what());
  }
}

// A folder of this process's own under the temp folder (one per process, so that parallel
// fuzzing jobs do not share files), created on first use and removed at exit.
class ScratchDir {
 public:
  ScratchDir() : path_(fs::temp_directory_path() / ("intrinsic-fuzz-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

inline const fs::path& scratch_dir() {
  static const ScratchDir dir;
  return dir.path();
}

inline void write_file(const fs::path& path, std::string_view bytes) {
  // A new file rather than a truncated one: ext4 flushes a file that was truncated and
  // rewritten when it is closed, which would make every run wait for the disk.
  std::error_code ignored;
  fs::remove(path, ignored);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) fail("cannot write the scratch file " + path.string());
}

// The input as the file scratch_dir() / name, for the readers that take a path.
inline fs::path input_file(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const fs::path path = scratch_dir() / name;
  write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  return path;
}

// The archive format: files, each introduced by a header line "== <name>" at the start of the
// input or after a '\n'; a file's content runs from after its header line to the '\n' before
// the next header (or to the end of the input). Bytes before the first header are ignored.
//
//   == rgb.txt
//   1.0 rgb/1.png
//   == depth.txt
//   1.0 depth/1.png
struct ArchiveFile {
  std::string name;
  std::string_view content;
};

inline std::vector<ArchiveFile> split_archive(std::string_view input) {
  constexpr std::string_view kSeparator = "\n== ";
  std::vector<ArchiveFile> files;
  std::size_t header = input.starts_with(kSeparator.substr(1)) ? 0 : input.find(kSeparator);
  if (header != 0 && header != std::string_view::npos) ++header;
  while (header != std::string_view::npos) {
    const std::size_t name_begin = header + kSeparator.size() - 1;
    const std::size_t name_end = input.find('\n', name_begin);
    if (name_end == std::string_view::npos) {
      files.push_back({std::string(input.substr(name_begin)), {}});
      break;
    }
    const std::size_t next = input.find(kSeparator, name_end);
    const std::size_t content_end = next == std::string_view::npos ? input.size() : std::max(next, name_end + 1);
    files.push_back({std::string(input.substr(name_begin, name_end - name_begin)),
                     input.substr(name_end + 1, content_end - (name_end + 1))});
    header = next == std::string_view::npos ? next : next + 1;
  }
  return files;
}

// Makes `folder` hold, of the files named in `names`, exactly those the archive has (the last
// one of a name wins); other names in the archive are ignored, files not in `names` left alone.
inline void lay_out(const fs::path& folder, const std::uint8_t* data, std::size_t size,
                    std::initializer_list<const char*> names) {
  const std::vector<ArchiveFile> files =
      split_archive(std::string_view(reinterpret_cast<const char*>(data), size));
  for (const char* name : names) {
    const auto file = std::find_if(files.rbegin(), files.rend(), [&](const ArchiveFile& f) { return f.name == name; });
    const fs::path path = folder / name;
    if (file == files.rend()) {
      std::error_code ignored;
      fs::remove(path, ignored);
    } else {
      write_file(path, file->content);
    }
  }
}

}  // namespace intrinsic::fuzz
