// Internal: a large output written piece by piece without holding it, atomically as every writer
// of the library (STYLE.md habit 11): the pieces go to a temporary file beside the path, and
// commit() renames it over the path once all is written. The temporary is write_file_atomic's
// (temporary_files.h: named `.NAME.pointvis-tmp-<hex>`, locked, removed on signals). Destroyed before commit(), it removes the
// temporary, so a failure never leaves a partial file. Errors: Error(write_failed) naming the path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "temporary_files.h"

namespace pointvis {

class StreamedFile {
 public:
  /// Movable, not copyable.
  explicit StreamedFile(const std::string& path);

  /// Writes `bytes` at `offset` of the file (pieces may come in any order).
  void write_at(std::uint64_t offset, std::span<const std::byte> bytes);
  /// Writes `bytes` after the last byte written by append.
  void append(std::span<const std::byte> bytes);
  /// Flushes, closes and renames the temporary over the path.
  void commit();

 private:
  std::string path_;  // named by every error
  HeldTemporary temporary_;  // dropped (removed) on failure and when destroyed uncommitted
  std::uint64_t appended_ = 0;
};

}  // namespace pointvis
