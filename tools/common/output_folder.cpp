#include "common/output_folder.hpp"

#include <unistd.h>

#include <string>
#include <system_error>

#include "intrinsic/core/error.hpp"

namespace intrinsic::tools {
namespace {

namespace fs = std::filesystem;

fs::path sibling(const fs::path& target, const std::string& tag) {
  return target.parent_path() / ("." + target.filename().string() + "." + tag + "-" + std::to_string(::getpid()));
}

}  // namespace

StagedFolder::StagedFolder(fs::path target, bool overwrite) : target_(std::move(target)) {
  if (target_.filename().empty()) target_ = target_.parent_path();  // "out/" names "out"
  if (target_.empty()) throw InvalidArgument("output folder: empty path");
  target_ = fs::absolute(target_);
  if (fs::exists(target_)) {
    if (!fs::is_directory(target_)) throw IoError(target_.string() + ": exists and is not a folder");
    if (!fs::is_empty(target_) && !overwrite)
      throw IoError(target_.string() + ": folder is not empty (pass --force to replace it)");
  }
  fs::create_directories(target_.parent_path());
  staging_ = sibling(target_, "partial");
  fs::remove_all(staging_);
  fs::create_directory(staging_);
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void StagedFolder::commit() {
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
