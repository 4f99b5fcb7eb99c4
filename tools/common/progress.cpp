#include "common/progress.hpp"

#include <unistd.h>

#include <cstdio>

#include "intrinsic/core/timer.hpp"

namespace intrinsic::tools {

Progress::Progress(std::string label, std::size_t total, std::string unit)
    : label_(std::move(label)), total_(total), unit_(std::move(unit)), terminal_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::advance(std::size_t steps) {
  done_ += steps;
  if (terminal_) {
    draw(false);
    return;
  }
  const std::size_t decile = total_ > 0 ? done_ * 10 / total_ : 10;
  if (decile > last_reported_decile_ && done_ < total_) {
    last_reported_decile_ = decile;
    draw(false);
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  draw(true);
}

void Progress::draw(bool final_line) {
  constexpr int kWidth = 30;
  const double fraction = total_ > 0 ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  const double seconds = seconds_since(start_);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(kWidth - filled), '.');
  std::string rate;
  if (!unit_.empty() && seconds > 0.0) {
    char text[64];
    std::snprintf(text, sizeof text, ", %.1f %s/s", static_cast<double>(done_) / seconds, unit_.c_str());
    rate = text;
  }
  std::fprintf(stderr, "%s%s [%s] %zu/%zu %.1f s%s%s", terminal_ ? "\r" : "", label_.c_str(), bar.c_str(), done_,
               total_, seconds, rate.c_str(), terminal_ && !final_line ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace intrinsic::tools
