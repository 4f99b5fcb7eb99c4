#pragma once

#include <filesystem>
#include <string>

namespace intrinsic::tools {

// An output folder written as a whole: the tool writes into path(), a hidden staging folder
// beside the target, and commit() moves it into place. Destroyed without commit() (an error),
// the staging folder is removed and the target is left as it was, so a failed run never leaves
// a half-written result.
class StagedFolder {
 public:
  // What a target folder that exists and holds files gets.
  enum class Existing {
    kRefuse,   // an error, before anything is written
    kReplace,  // replaced as a whole by commit()
    kMerge,    // kept: commit() moves each staged file in, replacing the target's file of that path
  };

  // Throws intrinsic::Error naming the target when it exists and is not a folder, when it holds
  // files and `existing` is kRefuse, or when the staging folder cannot be created beside it.
  StagedFolder(std::filesystem::path target, Existing existing);
  // kReplace when `overwrite`, else kRefuse.
  StagedFolder(std::filesystem::path target, bool overwrite)
      : StagedFolder(std::move(target), overwrite ? Existing::kReplace : Existing::kRefuse) {}
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  // Moves the staged folder into place (see Existing).
  void commit();
  // `message` with the staging folder's path replaced by the target's as it was given: errors
  // raised while writing into path() then name the file the user asked for.
  std::string for_target(std::string message) const;

 private:
  std::filesystem::path target_;  // absolute
  std::filesystem::path shown_;   // as given
  std::filesystem::path staging_;
  Existing existing_;
  bool committed_ = false;
};

// Removes the staging folders of every StagedFolder alive and not committed, for the tools'
// stop-signal thread (tool_main.hpp). A commit in progress finishes first: its folder is then in
// place, not removed.
void remove_staging_folders() noexcept;

}  // namespace intrinsic::tools
