#include "common/output_folder.hpp"

#include <unistd.h>

#include <mutex>
#include <set>
#include <string>
#include <system_error>

#include "intrinsic/core/error.hpp"

namespace intrinsic::tools {
namespace {

namespace fs = std::filesystem;

fs::path sibling(const fs::path& target, const std::string& tag) {
  // Appended piece by piece: "." + string trips GCC 12's -Wrestrict false positive here.
  std::string name = ".";
  name += target.filename().string();
  name += '.';
  name += tag;
  name += '-';
  name += std::to_string(::getpid());
  return target.parent_path() / name;
}

// The staging folders of the StagedFolders alive and not committed, for remove_staging_folders.
// The mutex is held while a folder is made, committed or removed.
std::mutex g_staging_mutex;
std::set<fs::path> g_staging_folders;

// Moves every file of `from` into `into`, replacing files of the same path and keeping the others.
void merge_into(const fs::path& from, const fs::path& into) {
  fs::create_directories(into);
  for (const fs::directory_entry& entry : fs::directory_iterator(from)) {
    const fs::path destination = into / entry.path().filename();
    if (entry.is_directory() && fs::is_directory(destination)) {
      merge_into(entry.path(), destination);
      continue;
    }
    if (fs::exists(destination) && fs::is_directory(destination) != entry.is_directory())
      fs::remove_all(destination);
    fs::rename(entry.path(), destination);  // replaces a file atomically
  }
}

}  // namespace

StagedFolder::StagedFolder(fs::path target, Existing existing) : target_(std::move(target)), existing_(existing) {
  if (target_.filename().empty()) target_ = target_.parent_path();  // "out/" names "out"
  if (target_.empty()) throw InvalidArgument("output folder: empty path");
  shown_ = target_;
  target_ = fs::absolute(target_);
  if (fs::exists(target_)) {
    if (!fs::is_directory(target_)) throw IoError(shown_.string() + ": exists and is not a folder");
    if (!fs::is_empty(target_) && existing_ == Existing::kRefuse)
      throw IoError(shown_.string() + ": folder is not empty (pass --force to replace it)");
  }
  // Before any work: a path under a regular file, or a read-only parent, fails here.
  staging_ = sibling(target_, "partial");
  const std::lock_guard lock(g_staging_mutex);
  g_staging_folders.insert(staging_);
  std::error_code error;
  fs::create_directories(target_.parent_path(), error);
  if (!error) fs::remove_all(staging_, error);
  if (!error) fs::create_directory(staging_, error);
  if (error) {
    g_staging_folders.erase(staging_);
    throw IoError(shown_.string() + ": cannot create the output folder: " + error.message());
  }
}

StagedFolder::~StagedFolder() {
  const std::lock_guard lock(g_staging_mutex);
  g_staging_folders.erase(staging_);
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void remove_staging_folders() noexcept {
  const std::lock_guard lock(g_staging_mutex);
  std::error_code ignored;
  for (const fs::path& folder : g_staging_folders) fs::remove_all(folder, ignored);
  g_staging_folders.clear();
}

std::string StagedFolder::for_target(std::string message) const {
  const std::string staged = staging_.string(), shown = shown_.string();
  for (std::size_t at = message.find(staged); at != std::string::npos; at = message.find(staged, at + shown.size()))
    message.replace(at, staged.size(), shown);
  return message;
}

void StagedFolder::commit() {
  const std::lock_guard lock(g_staging_mutex);
  g_staging_folders.erase(staging_);
  if (existing_ == Existing::kMerge && fs::exists(target_)) {
    try {
      merge_into(staging_, target_);
    } catch (const fs::filesystem_error& e) {
      throw IoError(shown_.string() + ": cannot move the output into place: " + e.code().message());
    }
    committed_ = true;
    fs::remove_all(staging_);
    return;
  }
  const fs::path previous = sibling(target_, "previous");
  const bool replace = fs::exists(target_);
  if (replace) {
    fs::remove_all(previous);
    fs::rename(target_, previous);
  }
  std::error_code error;
  fs::rename(staging_, target_, error);
  if (error) {
    if (replace) fs::rename(previous, target_);
    throw IoError(target_.string() + ": cannot move the output into place: " + error.message());
  }
  committed_ = true;
  if (replace) fs::remove_all(previous);
}

}  // namespace intrinsic::tools
