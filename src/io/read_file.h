// Internal: a file read piece by piece at computed offsets (POSIX pread), for the chunked readers.
// Errors are Error(bad_input) naming the path and the reason (errno).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "posix_file.h"

namespace pointvis {

class ReadFile {
 public:
  /// Opens `path` for reading; a folder or an unopenable file is an error. Movable, not copyable.
  explicit ReadFile(const std::string& path);

  /// The size when opened (0 for pipes and devices, which the chunked readers do not take).
  std::uint64_t size() const { return size_; }
  /// Reads up to into.size() bytes at `offset`; returns how many (fewer only at the end of the file).
  std::size_t read_at(std::uint64_t offset, std::span<std::byte> into) const;
  /// Reads exactly into.size() bytes at `offset`, or throws saying the file ended (was it truncated
  /// while being read?).
  void read_exactly(std::uint64_t offset, std::span<std::byte> into) const;
  /// Asks the system to start reading [offset, offset + length) into the page cache now
  /// (posix_fadvise WILLNEED), so that a later read of it need not wait for the disk. A hint:
  /// never fails.
  void will_need(std::uint64_t offset, std::uint64_t length) const;

 private:
  std::string path_;  // named by every error
  FileDescriptor fd_;
  std::uint64_t size_ = 0;
};

}  // namespace pointvis
