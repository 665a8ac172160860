#include "progress.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <ostream>

namespace pointvis::cli {
namespace {

using Clock = std::chrono::steady_clock;

// What a step of compute_visible_masks is called on the line.
std::string step_label(std::string_view step) {
  if (step == "normals") return "normals";
  if (step == "spacing") return "point spacing";
  if (step == "spacings") return "spacing per point";
  if (step == "noise") return "measuring the noise";
  if (step == "order") return "spatial order";
  return std::string(step);
}

}  // namespace

bool stderr_is_terminal() { return isatty(STDERR_FILENO) == 1; }

ProgressMode progress_mode(bool quiet, bool always, const std::ostream& err) {
  if (quiet) return ProgressMode::off;
  if (always) return ProgressMode::log;
  return &err == &std::cerr && stderr_is_terminal() ? ProgressMode::terminal : ProgressMode::off;
}

void add_progress_flag(CLI::App& cmd, bool& always) {
  cmd.add_flag("--progress", always,
               "Progress lines even where stderr is not a terminal (a log, a batch job): a line every 10 s "
               "and one as each long step ends");
}

ProgressLine::ProgressLine(std::ostream& err, std::string what, std::size_t total, ProgressMode mode)
    : err_(err), what_(std::move(what)), total_(total), mode_(mode), start_(Clock::now()), last_draw_(start_) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::advance(std::size_t n) {
  const std::size_t done = done_.fetch_add(n) + n;
  if (mode_ == ProgressMode::off) return;
  const auto now = Clock::now();
  const auto every = mode_ == ProgressMode::terminal ? std::chrono::milliseconds(100) : std::chrono::milliseconds(10000);
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_ || now - last_draw_ < every) return;
  // On a terminal the line shows the end too; a log gets its last line from finish().
  if (mode_ == ProgressMode::log && total_ > 0 && done >= total_) return;
  draw(done, now, false);
}

void ProgressLine::draw(std::size_t done, Clock::time_point now, bool last) {
  last_draw_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0;
  char line[200];
  if (total_ == 0 && last)  // the total is not known (yet): a text file being counted
    std::snprintf(line, sizeof line, "pointvis: %s %zu in %.1f s", what_.c_str(), done, seconds);
  else if (total_ == 0)
    std::snprintf(line, sizeof line, "pointvis: %s %zu", what_.c_str(), done);
  else if (last)
    std::snprintf(line, sizeof line, "pointvis: %s %zu/%zu in %.1f s", what_.c_str(), done, total_, seconds);
  else if (rate > 0 && done < total_)
    std::snprintf(line, sizeof line, "pointvis: %s %zu/%zu, %.1f/s, %.0f s left", what_.c_str(), done, total_, rate,
                  static_cast<double>(total_ - done) / rate);
  else
    std::snprintf(line, sizeof line, "pointvis: %s %zu/%zu", what_.c_str(), done, total_);
  if (mode_ == ProgressMode::terminal)
    err_ << "\r" << line << "\033[K" << std::flush;
  else
    err_ << line << "\n" << std::flush;
  drawn_ = true;
}

void ProgressLine::finish() {
  if (mode_ == ProgressMode::off) return;
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (mode_ == ProgressMode::terminal) {
    if (drawn_) err_ << "\r\033[K" << std::flush;
  } else {
    draw(done_.load(), Clock::now(), true);
  }
}

void StepProgressLines::operator()(std::string_view step, std::size_t done, std::size_t total) {
  if (mode_ == ProgressMode::off) return;
  std::lock_guard lock(mutex_);
  if (!line_ || step != step_) {
    if (line_) line_->finish();
    step_ = std::string(step);
    done_ = 0;
    line_ = std::make_unique<ProgressLine>(err_, step_label(step), total, mode_);
  }
  // A step reports how far it is, the line counts what was added since.
  if (done > done_) {
    line_->advance(done - done_);
    done_ = done;
  }
}

StepProgress StepProgressLines::callback() {
  return [this](std::string_view step, std::size_t done, std::size_t total) { (*this)(step, done, total); };
}

void StepProgressLines::finish() {
  std::lock_guard lock(mutex_);
  if (line_) line_->finish();
  line_.reset();
}

}  // namespace pointvis::cli
