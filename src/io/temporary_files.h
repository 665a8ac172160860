// Internal: the temporary files write_file_atomic has open, listed so that a signal handler can
// remove them (remove_temporary_files_now in files.h). Visible to the tests.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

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

}  // namespace pointvis
