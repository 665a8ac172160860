// Outputs written piece by piece, then renamed into place (streamed_file.h).
#include "streamed_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <random>
#include <system_error>
#include <utility>

#include "pointvis/error.h"

namespace pointvis {
namespace {

std::string reason(int error_number) { return std::generic_category().message(error_number); }

std::string random_suffix() {
  std::random_device device;
  const std::uint64_t value = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  static constexpr char kHex[] = "0123456789abcdef";
  std::string suffix(16, '0');
  for (std::size_t i = 0; i < suffix.size(); ++i) suffix[i] = kHex[(value >> (4 * i)) & 0xF];
  return suffix;
}

}  // namespace

StreamedFile::StreamedFile(const std::string& path) : path_(path) {
  for (int attempt = 0; attempt < 16 && fd_ < 0; ++attempt) {
    temp_path_ = path + ".tmp-" + random_suffix();
    fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST && errno != EINTR) break;
  }
  if (fd_ < 0) throw_write_failed(path, "cannot create the temporary file '" + temp_path_ + "': " + reason(errno));
}

StreamedFile::~StreamedFile() { discard(); }

StreamedFile::StreamedFile(StreamedFile&& other) noexcept
    : path_(std::move(other.path_)),
      temp_path_(std::move(other.temp_path_)),
      fd_(std::exchange(other.fd_, -1)),
      appended_(other.appended_) {
  other.temp_path_.clear();
}

StreamedFile& StreamedFile::operator=(StreamedFile&& other) noexcept {
  if (this != &other) {
    discard();
    path_ = std::move(other.path_);
    temp_path_ = std::move(other.temp_path_);
    fd_ = std::exchange(other.fd_, -1);
    appended_ = other.appended_;
    other.temp_path_.clear();
  }
  return *this;
}

void StreamedFile::discard() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_path_.empty()) ::unlink(temp_path_.c_str());
  temp_path_.clear();
}

void StreamedFile::write_at(std::uint64_t offset, std::span<const std::byte> bytes) {
  if (fd_ < 0) throw_write_failed(path_, "write after the file was committed or failed");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t put = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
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
  if (fd_ < 0) throw_write_failed(path_, "commit after the file was committed or failed");
  const std::string temp = temp_path_;
  auto fail = [&](const std::string& step, int error_number) {
    discard();
    throw_write_failed(path_, step + " '" + temp + "' failed: " + reason(error_number));
  };
  // On disk before the rename makes it visible under the real name (as write_file_atomic).
  if (::fsync(fd_) != 0 && errno != EINVAL && errno != EROFS) fail("flushing", errno);
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) fail("closing", errno);
  if (::rename(temp.c_str(), path_.c_str()) != 0) fail("renaming over the target", errno);
  temp_path_.clear();
}

}  // namespace pointvis
