// Internal: a whole file as read-only bytes, for parsers that only look at them once (src/io/).
//
// Why not read_file_bytes: copying a file out of the page cache into fresh memory costs a page
// fault per 4 KiB of the destination plus the copy, and std::vector zero-fills it first. Mapping
// the file read-only with MAP_POPULATE makes the page-cache pages themselves the bytes: for a
// 27 MB file, about 2 ms against 15-30 ms for a one-off read into new memory (issue 4).
//
// Regular files are mapped; pipes, character devices, empty files, and systems where mmap fails
// fall back to read_file_bytes. Errors are those of read_file_bytes: Error(bad_input) naming the
// path when the file cannot be opened or read.
//
// The one thing a mapping does that a read does not: if another process truncates the file while
// it is mapped, touching the lost pages raises SIGBUS. The library's own writers replace files by
// rename (write_file_atomic), which leaves a mapped file intact; truncating a file in place while
// it is being read is not supported.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace pointvis {

class FileView {
 public:
  /// Opens and maps (or reads) the whole of `path`. Movable, not copyable.
  explicit FileView(const std::string& path);

  std::span<const std::byte> bytes() const { return {data_, size_}; }

 private:
  struct Unmap {
    std::size_t size;  // of the mapping
    void operator()(void* mapping) const;
  };
  const std::byte* data_ = nullptr;
  std::size_t size_ = 0;
  std::unique_ptr<void, Unmap> mapping_;  ///< set when data_ is this mapping of size_ bytes
  std::vector<std::byte> copy_;  ///< the fallback's bytes
};

}  // namespace pointvis
