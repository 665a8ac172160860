// Piecewise file reads for the chunked readers (read_file.h).
#include "read_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "pointvis/error.h"

namespace pointvis {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, int error_number) {
  throw_bad_input(in_file(path), what + ": " + std::generic_category().message(error_number));
}

}  // namespace

ReadFile::ReadFile(const std::string& path) : path_(path) {
  struct stat info {};
  fd_ = open_for_reading(path, info);
  size_ = S_ISREG(info.st_mode) ? static_cast<std::uint64_t>(info.st_size) : 0;
#if defined(POSIX_FADV_SEQUENTIAL)
  // The chunked readers go front to back; a larger read-ahead window helps when the file is on disk.
  ::posix_fadvise(fd_.get(), 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
}

std::size_t ReadFile::read_at(std::uint64_t offset, std::span<std::byte> into) const {
  std::size_t done = 0;
  while (done < into.size()) {
    const ssize_t got = ::pread(fd_.get(), into.data() + done, into.size() - done, static_cast<off_t>(offset + done));
    if (got < 0) {
      if (errno == EINTR) continue;
      fail(path_, "read of " + std::to_string(into.size()) + " bytes at byte " + std::to_string(offset) + " failed",
           errno);
    }
    if (got == 0) break;
    done += static_cast<std::size_t>(got);
  }
  return done;
}

void ReadFile::will_need(std::uint64_t offset, std::uint64_t length) const {
#if defined(POSIX_FADV_WILLNEED)
  if (length > 0) ::posix_fadvise(fd_.get(), static_cast<off_t>(offset), static_cast<off_t>(length), POSIX_FADV_WILLNEED);
#else
  (void)offset;
  (void)length;
#endif
}

void ReadFile::read_exactly(std::uint64_t offset, std::span<std::byte> into) const {
  const std::size_t got = read_at(offset, into);
  if (got != into.size()) {
    ErrorLocation where = in_file(path_);
    where.byte_offset = static_cast<std::int64_t>(offset + got);
    throw_bad_input(where, "the file ends at byte " + std::to_string(offset + got) + ", before the " +
                               std::to_string(into.size()) + " bytes from byte " + std::to_string(offset) +
                               " that its header promised; was it truncated while being read?");
  }
}

}  // namespace pointvis
