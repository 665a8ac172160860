// Reading whole files, and writing outputs so that nothing the user has is ever destroyed
// (STYLE.md habit 11): what every reader and writer of the library goes through.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace pointvis {

/// Whole file into memory; Error(bad_input) naming the path when it cannot be opened or read.
/// A file whose size is not known in advance (a pipe, a device, a file that grows while it is read)
/// is read up to `max_unsized_bytes` (default: max_unsized_read_bytes()); one that goes on beyond
/// is Error(bad_input) naming it, so an endless input ends in an error, never in exhausted memory.
std::vector<std::byte> read_file_bytes(const std::string& path);
std::vector<std::byte> read_file_bytes(const std::string& path, std::uint64_t max_unsized_bytes);

/// The most bytes read_file_bytes (and every reader) takes from a file of unknown size: a third of
/// the physical memory, and at most a third of the address space the process may use (RLIMIT_AS),
/// so that the buffer's last doubling (old and new held at once) still fits.
std::uint64_t max_unsized_read_bytes();

/// Writes `bytes` to `path`, never leaving a partial or destroyed file behind:
/// - "-" is standard output.
/// - A path that exists and is not a regular file (a character or block device, a FIFO, a socket)
///   is opened and written in place: it is never replaced by a regular file.
/// - A symbolic link (or a chain of them) is followed: its final target is replaced, the link kept.
/// - Otherwise the bytes go to a temporary file beside the (final) target, which is flushed to
///   disk and then renamed over the target, so the target holds either its old contents or all of
///   the new ones. A replaced file keeps its permission bits. Missing parent folders are created
///   first, as `mkdir -p` would.
/// Temporaries are named `.NAME.pointvis-tmp-XXXXXXXXXXXXXXXX` and hold an advisory lock while
/// in use, so a later write to NAME recognises those a dead process left behind and removes them;
/// remove_temporary_files_now() removes this process's own (for signal handlers).
/// Throws Error(write_failed) naming the path, the step that failed and the system's reason.
void write_file_atomic(const std::string& path, std::span<const std::byte> bytes);
void write_file_atomic(const std::string& path, const std::string& text);

/// Writes files as write_file_atomic does (each one whole, flushed to disk, then renamed over its
/// target), one after another on a thread of its own, so that a producer of many outputs (a mask
/// or an image per view) goes on while each is flushed: the flushes of `pointvis visible
/// --cameras --out-dir` had its views wait about 1 s in 11.5 s for 1,000 views of 10^6 points
/// (docs/performance.md). The stale temporaries of a folder are looked for once, at the first file
/// written there, rather than at every file. Each file ends as write_file_atomic leaves it (links
/// followed, special files written in place, permissions kept); only the moment it is written
/// differs.
class FileWriteQueue {
 public:
  /// A failed write: its path, the caller's tag, the error's what() (naming the path) and the
  /// error itself (Error(write_failed), to rethrow).
  struct Failure {
    std::string path;
    std::size_t tag = 0;
    std::string message;
    std::exception_ptr error;
  };

  /// `max_queued_bytes`: write() waits while the files queued and not yet written hold more.
  explicit FileWriteQueue(std::size_t max_queued_bytes = std::size_t{16} << 20);
  /// Waits for the files queued (finish()); a failure not heard through finish() is dropped.
  ~FileWriteQueue();
  FileWriteQueue(const FileWriteQueue&) = delete;
  FileWriteQueue& operator=(const FileWriteQueue&) = delete;

  /// Queues `bytes` for `path`, with `tag` (the caller's number for it, such as a view's index) for
  /// finish()'s report; waits while the queue holds more than max_queued_bytes. Throws
  /// Error(write_failed) with the first earlier write's failure, so that a producer stops soon
  /// after a write fails (a full disk) rather than computing outputs that cannot be written; the
  /// file that failed is reported by finish() as well. Throws std::logic_error after finish().
  void write(std::string path, std::string bytes, std::size_t tag = 0);
  /// Waits until every queued file is written or has failed; the failures, in the order queued.
  std::vector<Failure> finish();

 private:
  struct State;  // the queue and its writer thread (file_write_queue.cpp)
  std::unique_ptr<State> state_;
};

/// Removes every temporary file this process's write_file_atomic calls have open right now.
/// Async-signal-safe (it only reads lock-free atomics and calls unlink), for a front end's
/// SIGINT/SIGTERM handler; a write whose temporary was removed fails instead of renaming.
void remove_temporary_files_now() noexcept;

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that call remove_temporary_files_now() and then
/// end the process by the same signal (default action), so an interrupted command leaves no
/// temporary files. For programs (the CLI); a library user decides about its own signals.
void remove_temporary_files_on_signals();

/// A file or folder a command names, with what it is called on the command line ("-o", "--mask",
/// "INPUT"), so messages say which option is at fault.
struct NamedPath {
  std::string path;
  std::string name;
};

/// What a command will read and write, checked before any work starts, so a long run never fails
/// at its end for a reason known at its beginning:
/// - `outputs`: files. Missing parent folders are created (as `mkdir -p`); the folder that will
///   hold each (a symbolic link's final target) must accept a new file (checked by creating and
///   removing one); an existing folder in an output's place is refused. "-" (standard output)
///   may appear once.
/// - `folders`: output folders (for example one mask per view); created when missing, and
///   checked the same way.
/// - An output that is the same file as an input, compared by identity (device and inode, so
///   hard links, symbolic links and other spellings are caught), is refused; so are two outputs
///   naming one file.
/// Throws Error(bad_argument) for an output that is an input or another output, and
/// Error(write_failed) naming the path and the reason for a location that cannot be written.
void prepare_outputs(std::span<const NamedPath> inputs, std::span<const NamedPath> outputs,
                     std::span<const NamedPath> folders = {});

}  // namespace pointvis
