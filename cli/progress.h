// Progress of long work. On a terminal: "pointvis: views 120/1000, 24.1/s, 36 s left", redrawn in
// place at most ten times a second and cleared when the step ends. With --progress (a log, a pipe,
// a batch job): the same line as a line of its own every ten seconds, and one when the step ends
// ("pointvis: normals 5000000/5000000 in 41.3 s"). Nothing otherwise, and nothing with --quiet.
// Safe to advance from several threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "pointvis/pipeline.h"

namespace CLI {
class App;
}

namespace pointvis::cli {

enum class ProgressMode {
  off,
  terminal,  ///< one line redrawn in place
  log,       ///< a line now and then, and one per step
};

/// off with `quiet`; log with `always` (--progress); else terminal where stderr is one and `err` is
/// std::cerr, off elsewhere.
ProgressMode progress_mode(bool quiet, bool always, const std::ostream& err);

/// Adds --progress (stored in `always`) to a command that reports progress.
void add_progress_flag(CLI::App& cmd, bool& always);

class ProgressLine {
 public:
  ProgressLine(std::ostream& err, std::string what, std::size_t total, ProgressMode mode);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  /// Counts `n` more units done; redraws when the last line is old enough.
  void advance(std::size_t n = 1);
  /// The step ends: clears the line on a terminal, writes the step's last line in a log (once;
  /// the destructor calls it too).
  void finish();

 private:
  void draw(std::size_t done, std::chrono::steady_clock::time_point now, bool last);

  std::ostream& err_;
  std::string what_;
  std::size_t total_;
  ProgressMode mode_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool drawn_ = false, finished_ = false;
};

/// VisibleMasksSettings::progress as progress lines: one ProgressLine per step, the previous one
/// finished when the next step starts.
class StepProgressLines {
 public:
  StepProgressLines(std::ostream& err, ProgressMode mode) : err_(err), mode_(mode) {}
  void operator()(std::string_view step, std::size_t done, std::size_t total);
  /// This object as a StepProgress (it must outlive the callback's use).
  StepProgress callback();
  void finish();

 private:
  std::ostream& err_;
  ProgressMode mode_;
  std::mutex mutex_;
  std::string step_;
  std::size_t done_ = 0;
  std::unique_ptr<ProgressLine> line_;
};

/// Whether stderr is a terminal (progress lines only make sense there).
bool stderr_is_terminal();

}  // namespace pointvis::cli
