// Internal: the temporary files write_file_atomic has open, listed so that a signal handler can
// remove them (remove_temporary_files_now in files.h). Visible to the tests.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include "posix_file.h"

namespace pointvis {

inline constexpr std::size_t kTemporarySlots = 256;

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
/// is a folder is refused. `remove_stale` false: the caller removed the stale temporaries of the
/// whole folder itself (remove_stale_temporaries_in_folder), so none is looked for here.
struct TemporaryBeside {
  std::string target;  ///< the final target of `path`, to rename the temporary over
  std::string path;    ///< the temporary
  FileDescriptor fd;   ///< open for writing and locked (the lock goes when it closes)
};
TemporaryBeside create_temporary_beside(const std::string& path, bool remove_stale = true);

/// A temporary of create_temporary_beside held as every atomic output holds its own
/// (write_file_atomic, StreamedFile, the MPI driver's shared files): open and locked, registered
/// while it exists, and closed and removed when dropped or destroyed unless renamed over its
/// target. Movable; a moved-from or default-constructed one holds nothing.
class HeldTemporary {
 public:
  HeldTemporary() = default;
  explicit HeldTemporary(const std::string& path, bool remove_stale = true);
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

/// Removes the stale temporaries of every target in `folder` (`.*.pointvis-tmp-<16 characters>`,
/// unlocked and more than a few seconds old): one scan for the many files a FileWriteQueue writes
/// there, where write_file_atomic scans the folder for each file's own.
void remove_stale_temporaries_in_folder(const std::string& folder);

/// write_file_atomic without its look for the target's stale temporaries: the caller removed those
/// of the whole folder (remove_stale_temporaries_in_folder).
void write_file_atomic_in_scanned_folder(const std::string& path, std::span<const std::byte> bytes);

}  // namespace pointvis
