// Whole-file reads (include/pointvis/files.h); writes are in file_write.cpp.
//
// POSIX calls rather than iostreams: they report why they failed (errno), which the messages name.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "file_view.h"
#include "posix_file.h"
#include "pointvis/error.h"
#include "pointvis/files.h"

namespace pointvis {
namespace {

[[noreturn]] void fail_read(const std::string& path, const std::string& what, int error_number) {
  ErrorLocation where;
  where.file = path;
  throw_bad_input(where, what + ": " + os_reason(error_number));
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

// One bulk read of the announced size, then on in chunks for pipes and files that grew, up to
// `max_unsized` bytes beyond the announced size.
std::vector<std::byte> read_all(int fd, const struct stat& info, const std::string& path, std::uint64_t max_unsized) {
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
  const std::uint64_t limit = static_cast<std::uint64_t>(bytes.size()) + max_unsized;
  for (;;) {
    const std::size_t got = read_some(chunk.data(), chunk.size(), bytes.size());
    if (got == 0) return bytes;
    if (bytes.size() + got > limit) {
      ErrorLocation where;
      where.file = path;
      char mib[32];
      std::snprintf(mib, sizeof mib, "%g", static_cast<double>(max_unsized) / (1 << 20));
      throw_bad_input(where, std::string("read more than ") + mib +
                                 " MiB without reaching the end; expected a file that ends (a pipe or device is read "
                                 "up to a third of the memory this process may use)");
    }
    // Growing by doubling, but never past the limit: the buffer stays within it.
    if (bytes.capacity() < bytes.size() + got)
      bytes.reserve(static_cast<std::size_t>(
          std::min<std::uint64_t>(limit, std::max<std::uint64_t>(2 * bytes.capacity(), bytes.size() + got))));
    bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(got));
  }
}

}  // namespace

FileDescriptor open_for_reading(const std::string& path, struct stat& info) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) fail_read(path, "cannot open for reading", errno);
  FileDescriptor file(fd);  // closed if a check below throws
  if (::fstat(fd, &info) != 0) fail_read(path, "cannot query the file", errno);
  if (S_ISDIR(info.st_mode)) fail_read(path, "cannot read", EISDIR);
  return file;
}

void FileView::Unmap::operator()(void* mapping) const { ::munmap(mapping, size); }

FileView::FileView(const std::string& path) {
  struct stat info {};
  const FileDescriptor fd = open_for_reading(path, info);
  // The mapping outlives the descriptor; closing it does not unmap.
  if (void* mapping = map_whole_file(fd.get(), info)) {
    size_ = static_cast<std::size_t>(info.st_size);
    mapping_ = std::unique_ptr<void, Unmap>(mapping, Unmap{size_});
    data_ = static_cast<const std::byte*>(mapping);
    return;
  }
  copy_ = read_all(fd.get(), info, path, max_unsized_read_bytes());
  data_ = copy_.data();
  size_ = copy_.size();
}

std::vector<std::byte> read_file_bytes(const std::string& path) { return read_file_bytes(path, max_unsized_read_bytes()); }

std::vector<std::byte> read_file_bytes(const std::string& path, std::uint64_t max_unsized_bytes) {
  struct stat info {};
  const FileDescriptor fd = open_for_reading(path, info);
  return read_all(fd.get(), info, path, max_unsized_bytes);
}

std::uint64_t max_unsized_read_bytes() {
  // A third, not a half: the buffer grows by doubling, so while it is moved to its last size the old
  // and the new one are both held, up to 1.5 x the limit; at a half of RLIMIT_AS that left too
  // little for the rest of the process, which then ran out of memory instead of reporting the input.
  std::uint64_t limit = std::uint64_t{4} << 30;  // where the physical memory is unknown
  const long pages = ::sysconf(_SC_PHYS_PAGES), page_size = ::sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page_size > 0) limit = static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size) / 3;
  struct rlimit address_space {};
  if (::getrlimit(RLIMIT_AS, &address_space) == 0 && address_space.rlim_cur != RLIM_INFINITY)
    limit = std::min<std::uint64_t>(limit, static_cast<std::uint64_t>(address_space.rlim_cur) / 3);
  return limit;
}

}  // namespace pointvis
