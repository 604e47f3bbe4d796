#include "clients/cli/progress.h"

#include <unistd.h>

#include <cstdio>

namespace rivet::client {

ProgressBar::ProgressBar(std::string label, int total, bool wanted)
    : label_(std::move(label)), total_(total), drawing_(wanted && ::isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() {
  if (drawing_) {
    Draw();
    std::fputc('\n', stderr);
  }
}

void ProgressBar::Step(int count) {
  done_ += count;
  if (!drawing_) return;
  // Redrawing a terminal line thousands of times a second would cost more than the export.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(100) && done_ != total_) return;
  last_draw_ = now;
  Draw();
}

void ProgressBar::Print(const std::string& line) {
  Clear();
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
  if (drawing_) Draw();
}

void ProgressBar::Draw() {
  constexpr int kWidth = 30;
  if (total_ > 0) {
    const int filled = done_ >= total_ ? kWidth : done_ * kWidth / total_;
    std::fprintf(stderr, "\r%s [%s%s] %d/%d", label_.c_str(),
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(), done_, total_);
  } else {
    std::fprintf(stderr, "\r%s %d", label_.c_str(), done_);
  }
  std::fflush(stderr);
}

void ProgressBar::Clear() {
  if (drawing_) std::fprintf(stderr, "\r\033[2K");
}

}  // namespace rivet::client
