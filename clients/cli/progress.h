#pragma once
// A one-line progress bar on stderr for long work (a batch of files, a big export). It draws
// only when stderr is a terminal and the caller wants it, so piped or logged output stays
// clean; results go to stdout through Print, which keeps the bar below them.
#include <chrono>
#include <string>

namespace rivet::client {

class ProgressBar {
 public:
  // total <= 0: unknown, the bar shows a count instead of a fraction.
  ProgressBar(std::string label, int total, bool wanted);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Step(int count = 1);
  // Prints one line of results to stdout.
  void Print(const std::string& line);
  bool drawing() const { return drawing_; }

 private:
  void Draw();
  void Clear();

  std::string label_;
  int total_;
  int done_ = 0;
  bool drawing_;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace rivet::client
