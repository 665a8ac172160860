// Internal: the small POSIX helpers the file readers and writers share (src/io/file_*.cpp).
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>
#include <utility>

namespace pointvis {

/// Thread-safe text for an errno value (strerror itself may share a static buffer).
inline std::string os_reason(int error_number) { return std::generic_category().message(error_number); }

/// Owns a descriptor (or none: -1) and closes it on every path out of its scope, so that the
/// types holding one need no destructor or moves of their own. Close errors matter only for
/// writes, which close explicitly (close_now) and check.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd = -1) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(FileDescriptor&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  FileDescriptor& operator=(FileDescriptor&& other) noexcept {
    FileDescriptor old(std::exchange(fd_, std::exchange(other.fd_, -1)));  // closes the one held before
    return *this;
  }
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

/// `path` opened for reading, and `info` describing it (fstat). Error(bad_input) naming the path
/// when it cannot be opened or queried, or is a folder.
FileDescriptor open_for_reading(const std::string& path, struct stat& info);

/// The file a write to `path` lands in: symbolic links followed to their final target (which need
/// not exist yet: a dangling link's target is created). Error(write_failed) for a link loop.
std::string resolve_output_target(const std::string& path);

}  // namespace pointvis
