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

// Writes `text` byte for byte (no newline translation) to `path` through write_atomically, for
// JSON reports and other text files. Throws IoError naming `path` when it cannot be written.
void write_text_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace intrinsic::io
