// Internal: the small POSIX helpers the file readers and writers share (src/io/file_*.cpp).
#pragma once

#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>

namespace pointvis {

/// Thread-safe text for an errno value (strerror itself may share a static buffer).
inline std::string os_reason(int error_number) { return std::generic_category().message(error_number); }

/// Closes the descriptor on every path out of a function; close errors matter only for writes,
/// which close explicitly and check.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }
  /// Closes now; returns 0 or the errno of the failed close.
  int close_now() {
    const int fd = fd_;
    fd_ = -1;
    return ::close(fd) == 0 ? 0 : errno;
  }

 private:
  int fd_;
};

/// The file a write to `path` lands in: symbolic links followed to their final target (which need
/// not exist yet: a dangling link's target is created). Error(write_failed) for a link loop.
std::string resolve_output_target(const std::string& path);

}  // namespace pointvis
