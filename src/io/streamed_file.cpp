// Outputs written piece by piece, then renamed into place (streamed_file.h).
#include "streamed_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "pointvis/error.h"
#include "posix_file.h"
#include "temporary_files.h"

namespace pointvis {
namespace {

std::string reason(int error_number) { return std::generic_category().message(error_number); }

// Pieces are written at their offsets, which a device or FIFO cannot take, and write_file_atomic's
// rule is never to replace one by a regular file.
const std::string& regular_or_new(const std::string& path) {
  struct stat info {};
  if (::stat(resolve_output_target(path).c_str(), &info) == 0 && !S_ISREG(info.st_mode) && !S_ISDIR(info.st_mode))
    throw_write_failed(path, "is not a regular file; expected a regular file or a new path (this output is written in "
                             "pieces at their offsets)");
  return path;
}

}  // namespace

StreamedFile::StreamedFile(const std::string& path) : path_(path), temporary_(regular_or_new(path)) {}

void StreamedFile::write_at(std::uint64_t offset, std::span<const std::byte> bytes) {
  if (temporary_.fd() < 0) throw_write_failed(path_, "write after the file was committed or failed");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t put =
        ::pwrite(temporary_.fd(), bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) {
      const int error_number = put < 0 ? errno : EIO;
      const std::string temp = temporary_.path();
      temporary_.drop();
      throw_write_failed(path_, "writing " + std::to_string(bytes.size()) + " bytes at byte " + std::to_string(offset) +
                                    " of '" + temp + "' failed: " + reason(error_number));
    }
    done += static_cast<std::size_t>(put);
  }
}

void StreamedFile::append(std::span<const std::byte> bytes) {
  write_at(appended_, bytes);
  appended_ += bytes.size();
}

void StreamedFile::commit() {
  if (temporary_.fd() < 0) throw_write_failed(path_, "commit after the file was committed or failed");
  const std::string temp = temporary_.path();
  auto fail = [&](const std::string& step, int error_number) {
    temporary_.drop();
    throw_write_failed(path_, step + " '" + temp + "' failed: " + reason(error_number));
  };
  // On disk before the rename makes it visible under the real name (as write_file_atomic).
  if (::fsync(temporary_.fd()) != 0 && errno != EINVAL && errno != EROFS) fail("flushing", errno);
  if (const int rename_error = temporary_.rename_over_target(); rename_error != 0)
    fail("renaming over the target", rename_error);
}

}  // namespace pointvis
