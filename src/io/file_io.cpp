// Whole-file reads and atomic writes (include/pointvis/io.h, STYLE.md habit 11).
//
// POSIX calls rather than iostreams: they report why they failed (errno), which the messages name,
// and they let the writer check every step (write, fsync, close, rename) of an atomic replace.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "file_view.h"
#include "pointvis/error.h"
#include "pointvis/io.h"

namespace pointvis {
namespace {

// Thread-safe text for an errno value (strerror itself may share a static buffer).
std::string os_reason(int error_number) { return std::generic_category().message(error_number); }

[[noreturn]] void fail_read(const std::string& path, const std::string& what, int error_number) {
  ErrorLocation where;
  where.file = path;
  throw_bad_input(where, what + ": " + os_reason(error_number));
}

// Closes the descriptor on every path out of a function; close errors matter only for writes,
// which close explicitly and check.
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

std::string random_suffix() {
  std::random_device device;
  const std::uint64_t value = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  static constexpr char kHex[] = "0123456789abcdef";
  std::string suffix(16, '0');
  for (std::size_t i = 0; i < suffix.size(); ++i) suffix[i] = kHex[(value >> (4 * i)) & 0xF];
  return suffix;
}

// Opened for reading and known not to be a folder; `info` describes it.
int open_for_reading(const std::string& path, struct stat& info) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) fail_read(path, "cannot open for reading", errno);
  if (::fstat(fd, &info) != 0) {
    const int error_number = errno;
    ::close(fd);
    fail_read(path, "cannot query the file", error_number);
  }
  if (S_ISDIR(info.st_mode)) {
    ::close(fd);
    fail_read(path, "cannot read", EISDIR);
  }
  return fd;
}

// A read-only mapping of the whole of a regular, non-empty file, or nullptr where mapping is not
// possible (the caller then reads). MAP_POPULATE maps every page now, in one system call, instead
// of one page fault per 4 KiB as the parser walks the bytes.
void* map_whole_file(int fd, const struct stat& info) {
  if (!S_ISREG(info.st_mode) || info.st_size <= 0) return nullptr;
  int flags = MAP_PRIVATE;
#ifdef MAP_POPULATE
  flags |= MAP_POPULATE;
#endif
  void* mapping = ::mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ, flags, fd, 0);
  return mapping == MAP_FAILED ? nullptr : mapping;
}

// One bulk read of the announced size, then on in chunks for pipes and files that grew.
std::vector<std::byte> read_all(int fd, const struct stat& info, const std::string& path) {
  std::vector<std::byte> bytes(S_ISREG(info.st_mode) ? static_cast<std::size_t>(info.st_size) : 0);
  auto read_some = [&](std::byte* into, std::size_t capacity, std::size_t so_far) -> std::size_t {
    for (;;) {
      const ssize_t got = ::read(fd, into, capacity);
      if (got >= 0) return static_cast<std::size_t>(got);
      if (errno != EINTR) fail_read(path, "read failed after " + std::to_string(so_far) + " bytes", errno);
    }
  };
  std::size_t filled = 0;
  while (filled < bytes.size()) {
    const std::size_t got = read_some(bytes.data() + filled, bytes.size() - filled, filled);
    if (got == 0) {
      bytes.resize(filled);
      return bytes;
    }
    filled += got;
  }
  std::vector<std::byte> chunk(65536);
  for (;;) {
    const std::size_t got = read_some(chunk.data(), chunk.size(), bytes.size());
    if (got == 0) return bytes;
    bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(got));
  }
}

}  // namespace

FileView::FileView(const std::string& path) {
  struct stat info {};
  FileDescriptor fd(open_for_reading(path, info));
  // The mapping outlives the descriptor; closing it does not unmap.
  mapping_ = map_whole_file(fd.get(), info);
  if (mapping_ != nullptr) {
    data_ = static_cast<const std::byte*>(mapping_);
    size_ = static_cast<std::size_t>(info.st_size);
    return;
  }
  copy_ = read_all(fd.get(), info, path);
  data_ = copy_.data();
  size_ = copy_.size();
}

FileView::~FileView() {
  if (mapping_ != nullptr) ::munmap(mapping_, size_);
}

std::vector<std::byte> read_file_bytes(const std::string& path) {
  struct stat info {};
  FileDescriptor fd(open_for_reading(path, info));
  return read_all(fd.get(), info, path);
}

void write_file_atomic(const std::string& path, std::span<const std::byte> bytes) {
  std::string temp_path;
  int fd_value = -1;
  for (int attempt = 0; attempt < 16 && fd_value < 0; ++attempt) {
    temp_path = path + ".tmp-" + random_suffix();
    fd_value = ::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_value < 0 && errno != EEXIST && errno != EINTR) break;
  }
  if (fd_value < 0)
    throw_write_failed(path, "cannot create the temporary file '" + temp_path + "': " + os_reason(errno));
  FileDescriptor fd(fd_value);

  // Every failure from here on removes the temporary file, so nothing partial is left behind.
  auto fail = [&](const std::string& step, int error_number) {
    if (fd.get() >= 0) fd.close_now();
    ::unlink(temp_path.c_str());
    throw_write_failed(path, step + " '" + temp_path + "' failed: " + os_reason(error_number));
  };

  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t put = ::write(fd.get(), bytes.data() + written, bytes.size() - written);
    if (put < 0) {
      if (errno == EINTR) continue;
      fail("writing " + std::to_string(bytes.size()) + " bytes to", errno);
    }
    if (put == 0) fail("writing to", EIO);
    written += static_cast<std::size_t>(put);
  }
  // The data must be on disk before the rename makes it visible under the real name; otherwise a
  // crash could leave an empty file where the old one was.
  if (::fsync(fd.get()) != 0 && errno != EINVAL && errno != EROFS) fail("flushing", errno);
  if (const int close_error = fd.close_now(); close_error != 0) fail("closing", close_error);
  if (::rename(temp_path.c_str(), path.c_str()) != 0) {
    const int rename_error = errno;
    ::unlink(temp_path.c_str());
    throw_write_failed(path, "cannot rename '" + temp_path + "' over the target: " + os_reason(rename_error));
  }
}

void write_file_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

}  // namespace pointvis
