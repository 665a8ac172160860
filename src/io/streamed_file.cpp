// Outputs written piece by piece, then renamed into place (streamed_file.h).
#include "streamed_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <memory>
#include <system_error>
#include <utility>

#include "pointvis/error.h"
#include "posix_file.h"
#include "temporary_files.h"

namespace pointvis {
namespace {

std::string reason(int error_number) { return std::generic_category().message(error_number); }

}  // namespace

StreamedFile::StreamedFile(const std::string& path) : path_(path) {
  // Pieces are written at their offsets, which a device or FIFO cannot take, and write_file_atomic's
  // rule is never to replace one by a regular file.
  struct stat info {};
  if (::stat(resolve_output_target(path).c_str(), &info) == 0 && !S_ISREG(info.st_mode) && !S_ISDIR(info.st_mode))
    throw_write_failed(path, "is not a regular file; expected a regular file or a new path (this output is written in "
                             "pieces at their offsets)");
  TemporaryBeside temporary = create_temporary_beside(path);  // write_file_atomic's temporaries
  target_ = std::move(temporary.target);
  temp_path_ = std::move(temporary.path);
  fd_ = std::move(temporary.fd);
  registered_ = std::make_unique<RegisteredTemporary>(temp_path_);
}

StreamedFile::~StreamedFile() { discard(); }

// A moved-from file has no temporary left to remove.
StreamedFile::StreamedFile(StreamedFile&& other) noexcept
    : path_(std::move(other.path_)),
      target_(std::move(other.target_)),
      temp_path_(std::exchange(other.temp_path_, {})),
      registered_(std::move(other.registered_)),
      fd_(std::move(other.fd_)),
      appended_(other.appended_) {}

StreamedFile& StreamedFile::operator=(StreamedFile&& other) noexcept {
  if (this != &other) {
    discard();
    path_ = std::move(other.path_);
    target_ = std::move(other.target_);
    temp_path_ = std::exchange(other.temp_path_, {});
    registered_ = std::move(other.registered_);
    fd_ = std::move(other.fd_);
    appended_ = other.appended_;
  }
  return *this;
}

void StreamedFile::discard() noexcept {
  fd_ = FileDescriptor();
  if (!temp_path_.empty()) ::unlink(temp_path_.c_str());
  temp_path_.clear();
  registered_.reset();
}

void StreamedFile::write_at(std::uint64_t offset, std::span<const std::byte> bytes) {
  if (fd_.get() < 0) throw_write_failed(path_, "write after the file was committed or failed");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t put = ::pwrite(fd_.get(), bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) {
      const int error_number = put < 0 ? errno : EIO;
      const std::string temp = temp_path_;
      discard();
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
  if (fd_.get() < 0) throw_write_failed(path_, "commit after the file was committed or failed");
  const std::string temp = temp_path_;
  auto fail = [&](const std::string& step, int error_number) {
    discard();
    throw_write_failed(path_, step + " '" + temp + "' failed: " + reason(error_number));
  };
  // On disk before the rename makes it visible under the real name (as write_file_atomic).
  if (::fsync(fd_.get()) != 0 && errno != EINVAL && errno != EROFS) fail("flushing", errno);
  // Renamed while still open and locked, so no other run takes it for stale in between (as
  // write_file_atomic); a close error after the rename can no longer lose the data.
  if (::rename(temp.c_str(), target_.c_str()) != 0) fail("renaming over the target", errno);
  fd_.close_now();
  temp_path_.clear();
  registered_.reset();
}

}  // namespace pointvis
