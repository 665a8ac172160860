// Files written on a thread of their own (files.h, FileWriteQueue): the same writes as
// write_file_atomic, each folder's stale temporaries looked for once.
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include "pointvis/error.h"
#include "pointvis/files.h"
#include "temporary_files.h"

namespace pointvis {

struct FileWriteQueue::State {
  struct Job {
    std::string path;
    std::string bytes;
    std::size_t tag = 0;
  };

  std::size_t max_queued_bytes = 0;
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Job> jobs;             // under mutex
  std::size_t queued_bytes = 0;     // under mutex: of `jobs` and the one being written
  bool finished = false;            // under mutex
  std::vector<Failure> failures;    // under mutex
  ScannedFolders scanned;           // the writer thread's (create_temporary_beside)
  std::thread writer;               // started by the first write()

  void write_jobs();
};

FileWriteQueue::FileWriteQueue(std::size_t max_queued_bytes) : state_(std::make_unique<State>()) {
  state_->max_queued_bytes = max_queued_bytes;
}

FileWriteQueue::~FileWriteQueue() { finish(); }

void FileWriteQueue::write(std::string path, std::string bytes, std::size_t tag) {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  if (s.finished) throw std::logic_error("FileWriteQueue::write after finish()");
  const auto refuse = [&] {
    throw_write_failed(path, "not written, as an earlier file failed: " + s.failures.front().message);
  };
  if (!s.failures.empty()) refuse();
  // A file larger than the limit still goes, once the queue is empty.
  s.changed.wait(lock, [&] {
    return s.queued_bytes == 0 || s.queued_bytes + bytes.size() <= s.max_queued_bytes || !s.failures.empty();
  });
  if (!s.failures.empty()) refuse();
  s.queued_bytes += bytes.size();
  s.jobs.push_back({std::move(path), std::move(bytes), tag});
  if (!s.writer.joinable()) s.writer = std::thread([&s] { s.write_jobs(); });
  s.changed.notify_all();
}

std::vector<FileWriteQueue::Failure> FileWriteQueue::finish() {
  State& s = *state_;
  {
    const std::lock_guard lock(s.mutex);
    s.finished = true;
    s.changed.notify_all();
  }
  if (s.writer.joinable()) s.writer.join();
  const std::lock_guard lock(s.mutex);
  return std::exchange(s.failures, {});
}

void FileWriteQueue::State::write_jobs() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex);
      changed.wait(lock, [&] { return !jobs.empty() || finished; });
      if (jobs.empty()) return;  // finished, and nothing left
      job = std::move(jobs.front());
      jobs.pop_front();
    }
    std::exception_ptr error;
    std::string failure;
    try {
      write_file_atomic(job.path, std::as_bytes(std::span<const char>(job.bytes.data(), job.bytes.size())), scanned);
    } catch (const std::exception& e) {
      error = std::current_exception();
      failure = e.what();
    } catch (...) {
      error = std::current_exception();
      failure = "cannot write '" + job.path + "'";
    }
    const std::lock_guard lock(mutex);
    queued_bytes -= job.bytes.size();
    if (error) failures.push_back({job.path, job.tag, failure, error});
    changed.notify_all();
  }
}

}  // namespace pointvis
