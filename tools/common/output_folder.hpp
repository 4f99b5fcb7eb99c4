#pragma once

#include <filesystem>

namespace intrinsic::tools {

// An output folder written as a whole: the tool writes into path(), a hidden staging folder
// beside the target, and commit() moves it into place. Destroyed without commit() (an error),
// the staging folder is removed and the target is left as it was, so a failed run never leaves
// a half-written result.
class StagedFolder {
 public:
  // Throws intrinsic::Error when `target` exists and is not a folder, or is a non-empty folder
  // and `overwrite` is false.
  StagedFolder(std::filesystem::path target, bool overwrite);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  // Replaces the target (and what it held, when overwriting) with the staged folder.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace intrinsic::tools
