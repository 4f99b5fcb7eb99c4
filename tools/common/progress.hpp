#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace intrinsic::tools {

// A one-line progress bar on stderr: "label [#####.....] 12/40 3.1 s", with the rate when a
// unit is given ("..., 3.9 images/s"). Redrawn in place when stderr is a terminal; otherwise a
// line every 10% so logs stay short.
class Progress {
 public:
  Progress(std::string label, std::size_t total, std::string unit = "");
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::size_t steps = 1);
  void finish();

 private:
  void draw(bool final_line);

  std::string label_;
  std::size_t total_;
  std::string unit_;
  std::size_t done_ = 0;
  std::size_t last_reported_decile_ = 0;
  bool terminal_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace intrinsic::tools
