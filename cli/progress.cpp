#include "progress.h"

#include <unistd.h>

#include <cstdio>
#include <ostream>

namespace pointvis::cli {

bool stderr_is_terminal() { return isatty(STDERR_FILENO) == 1; }

ProgressLine::ProgressLine(std::ostream& err, std::string what, std::size_t total, bool enabled)
    : err_(err), what_(std::move(what)), total_(total), enabled_(enabled && stderr_is_terminal()),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::advance(std::size_t n) {
  const std::size_t done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || (now - last_draw_ < std::chrono::milliseconds(100) && done < total_)) return;
  last_draw_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0;
  char line[160];
  if (rate > 0 && done < total_)
    std::snprintf(line, sizeof line, "\rpointvis: %s %zu/%zu, %.1f/s, %.0f s left  ", what_.c_str(), done, total_, rate,
                  static_cast<double>(total_ - done) / rate);
  else
    std::snprintf(line, sizeof line, "\rpointvis: %s %zu/%zu  ", what_.c_str(), done, total_);
  err_ << line << std::flush;
  drawn_ = true;
}

void ProgressLine::finish() {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  if (drawn_) err_ << "\r\033[K" << std::flush;
  drawn_ = false;
}

}  // namespace pointvis::cli
