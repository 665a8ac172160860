// Internal: the temporary files write_file_atomic has open, listed so that a signal handler can
// remove them (remove_temporary_files_now in files.h). Visible to the tests.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <set>
#include <span>
#include <string>

#include "posix_file.h"

namespace pointvis {

inline constexpr std::size_t kTemporarySlots = 256;

/// Folders whose stale temporaries have been removed (create_temporary_beside).
using ScannedFolders = std::set<std::string>;

/// Lists `path` among the temporaries remove_temporary_files_now() removes, for the object's
/// lifetime. With every slot taken the path is not listed (a later write to the same target still
/// recognises the file as stale and removes it).
class RegisteredTemporary {
 public:
  explicit RegisteredTemporary(const std::string& path);
  ~RegisteredTemporary();
  RegisteredTemporary(const RegisteredTemporary&) = delete;
  RegisteredTemporary& operator=(const RegisteredTemporary&) = delete;

 private:
  std::string path_;  ///< owned here, so the slot's pointer stays valid until the destructor
  std::size_t slot_ = kTemporarySlots;
};

/// A temporary file for a new version of `path`, made as write_file_atomic makes its own (the one
/// policy for every atomic output, whole or written in pieces as streamed_file.h's): beside the
/// final target of `path` (symbolic links followed; missing parent folders created), named
/// `.NAME.pointvis-tmp-<16 hex digits>`, created exclusively (with the target's permission bits
/// when it exists) and locked, after the stale temporaries of that target are removed. The caller
/// registers it (RegisteredTemporary), writes, flushes and renames it over `target` while still
/// holding the descriptor, or unlinks it. Throws Error(write_failed) naming `path`; a target that
/// is a folder is refused. With `scanned` (a writer of many files: FileWriteQueue), the stale
/// temporaries of every target in the folder are removed instead, once: at the first temporary
/// made there, which adds the folder to `scanned`.
struct TemporaryBeside {
  std::string target;  ///< the final target of `path`, to rename the temporary over
  std::string path;    ///< the temporary
  FileDescriptor fd;   ///< open for writing and locked (the lock goes when it closes)
};
TemporaryBeside create_temporary_beside(const std::string& path, ScannedFolders* scanned = nullptr);

/// A temporary of create_temporary_beside held as every atomic output holds its own
/// (write_file_atomic, StreamedFile, the MPI driver's shared files): open and locked, registered
/// while it exists, and closed and removed when dropped or destroyed unless renamed over its
/// target. Movable; a moved-from or default-constructed one holds nothing.
class HeldTemporary {
 public:
  HeldTemporary() = default;
  explicit HeldTemporary(const std::string& path, ScannedFolders* scanned = nullptr);
  ~HeldTemporary() { drop(); }
  HeldTemporary(HeldTemporary&& other) noexcept;
  HeldTemporary& operator=(HeldTemporary&& other) noexcept;

  const std::string& path() const { return temporary_.path; }  ///< empty once dropped or renamed
  int fd() const { return temporary_.fd.get(); }                ///< -1 once dropped or renamed
  /// Renames the temporary over the target while it is still open and locked, so that no other
  /// run takes it for stale in between, then closes it (the data are in place; a close error can
  /// no longer lose them). Returns 0, or the errno of a failed rename (the temporary is still held).
  int rename_over_target() noexcept;
  /// Closes and removes the temporary now.
  void drop() noexcept;

 private:
  TemporaryBeside temporary_;
  std::unique_ptr<RegisteredTemporary> registered_;
};

/// write_file_atomic, the stale temporaries looked for once per folder (create_temporary_beside
/// with `scanned`) rather than at every file.
void write_file_atomic(const std::string& path, std::span<const std::byte> bytes, ScannedFolders& scanned);

}  // namespace pointvis
