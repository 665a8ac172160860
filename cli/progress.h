// A progress line for long work: "pointvis: views 120/1000, 24.1/s, 36 s left", redrawn in place
// on a terminal at most ten times a second, and nothing at all when stderr is not a terminal (logs,
// pipes, CI) or the user asked for --quiet. Safe to advance from several threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <mutex>
#include <string>

namespace pointvis::cli {

class ProgressLine {
 public:
  /// `enabled` false (or `err` not a terminal's stderr) makes every call a no-op.
  ProgressLine(std::ostream& err, std::string what, std::size_t total, bool enabled);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  /// Counts `n` more units done; redraws when the last redraw is old enough.
  void advance(std::size_t n = 1);
  /// Clears the line (called by the destructor too).
  void finish();

 private:
  std::ostream& err_;
  std::string what_;
  std::size_t total_;
  bool enabled_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool drawn_ = false;
};

/// Whether stderr is a terminal (progress lines only make sense there).
bool stderr_is_terminal();

}  // namespace pointvis::cli
