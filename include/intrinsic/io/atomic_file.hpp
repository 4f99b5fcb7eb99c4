#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

namespace intrinsic::io {

// Calls write(temporary) with a temporary path beside `target` (same folder, same extension,
// so format detection by extension still works), then renames it onto `target`. If `write`
// throws, the temporary is removed and `target` is left as it was. Creates missing parent
// folders.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& temporary)>& write);

// Removes the temporary files of the write_atomically calls in progress in this process.
// Async-signal-safe: a tool calls it from its handler of SIGINT, SIGTERM and the like, so that
// a run stopped by Ctrl-C or a kill leaves no partial file behind (a SIGKILL still can).
void remove_writes_in_progress() noexcept;

// Writes `text` byte for byte (no newline translation) to `path` through write_atomically, for
// JSON reports, other text files and images encoded in memory. Throws IoError naming `path`, and
// why (a full disk, a file size limit), when any byte cannot be written.
void write_text_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace intrinsic::io
