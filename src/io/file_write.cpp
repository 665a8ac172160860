// Writes that never destroy (include/pointvis/files.h, STYLE.md habit 11).
//
// A regular file is replaced by rename from a temporary beside it, so readers of the old file (and
// mappings of it) keep what they had and a failure leaves the old contents. What must not be
// replaced is written in place: devices and FIFOs (replacing /dev/null with a regular file is the
// bug this guards against), and a symbolic link, whose target is what the user means.
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <random>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/files.h"
#include "posix_file.h"
#include "temporary_files.h"

namespace pointvis {
namespace {

constexpr const char* kTemporaryMarker = ".pointvis-tmp-";

extern "C" void remove_temporaries_and_reraise(int signal_number) {
  remove_temporary_files_now();
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}

// ---- paths --------------------------------------------------------------------------------------
std::string random_suffix() {
  std::random_device device;
  const std::uint64_t value = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  static constexpr char kHex[] = "0123456789abcdef";
  std::string suffix(16, '0');
  for (std::size_t i = 0; i < suffix.size(); ++i) suffix[i] = kHex[(value >> (4 * i)) & 0xF];
  return suffix;
}

std::string folder_of(const std::string& path) {
  const std::string folder = std::filesystem::path(path).parent_path().string();
  return folder.empty() ? std::string(".") : folder;
}

std::string name_of(const std::string& path) { return std::filesystem::path(path).filename().string(); }

// Every write_file_atomic call ends here or in a successful write.
[[noreturn]] void fail(const std::string& path, const std::string& what, int error_number) {
  throw_write_failed(path, what + ": " + os_reason(error_number));
}

bool write_all(int fd, std::span<const std::byte> bytes, int* error_number) {
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t put = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (put < 0) {
      if (errno == EINTR) continue;
      *error_number = errno;
      return false;
    }
    if (put == 0) {
      *error_number = EIO;
      return false;
    }
    written += static_cast<std::size_t>(put);
  }
  return true;
}

void create_parent_folders(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) return;
  std::error_code ec;
  if (std::filesystem::is_directory(folder, ec)) return;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw_write_failed(path, "cannot create the folder '" + folder.string() + "': " + ec.message());
}

// A temporary older than this, unlocked, is stale even if its writer might only be between
// creating it and locking it (microseconds): the margin makes that race harmless.
constexpr std::time_t kStaleAfterSeconds = 5;

// Whether `name` is a temporary's: `.` + a target's name + kTemporaryMarker + 16 characters,
// of the target `prefix` names (".NAME" + kTemporaryMarker), or of any target where `prefix` is
// empty.
bool is_temporary_name(const std::string& name, const std::string& prefix) {
  if (!prefix.empty()) return name.size() == prefix.size() + 16 && name.compare(0, prefix.size(), prefix) == 0;
  const std::size_t marker = std::char_traits<char>::length(kTemporaryMarker);
  return name.size() > 1 + marker + 16 && name[0] == '.' && name.compare(name.size() - 16 - marker, marker, kTemporaryMarker) == 0;
}

// Removes the temporaries in `folder` (is_temporary_name with `prefix`) that no live writer holds
// locked: what a killed or crashed earlier run left behind.
void remove_stale_temporaries_in(const std::string& folder, const std::string& prefix) {
  DIR* dir = ::opendir(folder.c_str());
  if (dir == nullptr) return;
  std::vector<std::string> stale;
  while (const dirent* entry = ::readdir(dir)) {
    const std::string name = entry->d_name;
    if (!is_temporary_name(name, prefix)) continue;
    const std::string path = folder + "/" + name;
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) continue;
    struct stat info {};
    const bool old_regular = ::fstat(fd, &info) == 0 && S_ISREG(info.st_mode) &&
                             info.st_mtime + kStaleAfterSeconds < std::time(nullptr);
    if (old_regular && ::flock(fd, LOCK_EX | LOCK_NB) == 0) stale.push_back(path);
    ::close(fd);
  }
  ::closedir(dir);
  for (const std::string& path : stale) ::unlink(path.c_str());
}

// The stale temporaries of `target` (`.NAME.pointvis-tmp-*` beside it).
void remove_stale_temporaries(const std::string& target) {
  std::string prefix = ".";  // appended piece by piece: GCC 12 warns (-Wrestrict) falsely on "." + name
  prefix += name_of(target);
  prefix += kTemporaryMarker;
  remove_stale_temporaries_in(folder_of(target), prefix);
}

void write_in_place(const std::string& path, int fd, std::span<const std::byte> bytes) {
  int error_number = 0;
  if (!write_all(fd, bytes, &error_number))
    fail(path, "writing " + std::to_string(bytes.size()) + " bytes failed", error_number);
}

}  // namespace

std::string resolve_output_target(const std::string& path) {
  std::string current = path;
  for (int hop = 0; hop < 40; ++hop) {
    struct stat info {};
    if (::lstat(current.c_str(), &info) != 0 || !S_ISLNK(info.st_mode)) return current;
    std::vector<char> buffer(static_cast<std::size_t>(info.st_size > 0 ? info.st_size : PATH_MAX) + 1);
    const ssize_t length = ::readlink(current.c_str(), buffer.data(), buffer.size());
    if (length < 0) fail(path, "cannot read the symbolic link '" + current + "'", errno);
    std::string link(buffer.data(), static_cast<std::size_t>(length));
    current = (!link.empty() && link[0] == '/') ? link : (std::filesystem::path(current).parent_path() / link).string();
  }
  fail(path, "cannot follow the symbolic links", ELOOP);
}

TemporaryBeside create_temporary_beside(const std::string& path, ScannedFolders* scanned) {
  const std::string target = resolve_output_target(path);
  struct stat info {};
  const bool exists = ::stat(target.c_str(), &info) == 0;
  if (exists && S_ISDIR(info.st_mode)) fail(path, "cannot write a file here", EISDIR);
  create_parent_folders(target);
  if (scanned == nullptr)
    remove_stale_temporaries(target);
  else if (const std::string folder = folder_of(target); scanned->insert(folder).second)
    remove_stale_temporaries_in(folder, "");  // every target's, once for the folder
  const std::string prefix = folder_of(target) + "/." + name_of(target) + kTemporaryMarker;
  std::string temp_path;
  int fd = -1;
  int open_error = 0;
  for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
    temp_path = prefix + random_suffix();
    fd = ::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    open_error = errno;
    if (fd < 0 && open_error != EEXIST && open_error != EINTR) break;
  }
  if (fd < 0) fail(path, "cannot create a temporary file in '" + folder_of(target) + "'", open_error);
  // Held until the descriptor closes (by the writer, or by the kernel when the process dies): what
  // tells a later run that this temporary is in use.
  ::flock(fd, LOCK_EX | LOCK_NB);
  if (exists && S_ISREG(info.st_mode)) ::fchmod(fd, info.st_mode & 07777);  // a replaced file keeps its permissions
  return {target, temp_path, FileDescriptor(fd)};
}

HeldTemporary::HeldTemporary(const std::string& path, ScannedFolders* scanned)
    : temporary_(create_temporary_beside(path, scanned)),
      registered_(std::make_unique<RegisteredTemporary>(temporary_.path)) {}

HeldTemporary::HeldTemporary(HeldTemporary&& other) noexcept
    : temporary_{std::exchange(other.temporary_.target, {}), std::exchange(other.temporary_.path, {}),
                 std::move(other.temporary_.fd)},
      registered_(std::move(other.registered_)) {}

HeldTemporary& HeldTemporary::operator=(HeldTemporary&& other) noexcept {
  if (this != &other) {
    drop();
    temporary_.target = std::exchange(other.temporary_.target, {});
    temporary_.path = std::exchange(other.temporary_.path, {});
    temporary_.fd = std::move(other.temporary_.fd);
    registered_ = std::move(other.registered_);
  }
  return *this;
}

int HeldTemporary::rename_over_target() noexcept {
  if (::rename(temporary_.path.c_str(), temporary_.target.c_str()) != 0) return errno;
  temporary_.fd.close_now();
  temporary_.path.clear();
  registered_.reset();
  return 0;
}

void HeldTemporary::drop() noexcept {
  temporary_.fd = FileDescriptor();
  if (!temporary_.path.empty()) ::unlink(temporary_.path.c_str());
  temporary_.path.clear();
  registered_.reset();
}

namespace {

// write_file_atomic, looking for stale temporaries as create_temporary_beside does with `scanned`.
void write_atomically(const std::string& path, std::span<const std::byte> bytes, ScannedFolders* scanned) {
  if (path.empty()) throw_write_failed(path, "no output path given");
  if (path == "-") {
    write_in_place("<standard output>", STDOUT_FILENO, bytes);
    return;
  }
  const std::string target = resolve_output_target(path);
  struct stat info {};
  const bool exists = ::stat(target.c_str(), &info) == 0;
  if (exists && S_ISDIR(info.st_mode)) fail(path, "cannot write a file here", EISDIR);
  if (exists && !S_ISREG(info.st_mode)) {
    // A device, FIFO or socket: written in place, never replaced (O_NONBLOCK would make a FIFO
    // without a reader fail; a blocking open waits for one, as shell redirection does).
    int fd = -1;
    do {
      fd = ::open(target.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    } while (fd < 0 && errno == EINTR);
    if (fd < 0) fail(path, "cannot open for writing", errno);
    FileDescriptor file(fd);
    write_in_place(path, file.get(), bytes);
    if (const int close_error = file.close_now(); close_error != 0) fail(path, "closing failed", close_error);
    return;
  }

  HeldTemporary temporary(path, scanned);
  const std::string temp_path = temporary.path();

  // Every failure from here on removes the temporary file, so nothing partial is left behind.
  auto fail_and_remove = [&](const std::string& step, int error_number) {
    temporary.drop();
    fail(path, step, error_number);
  };
  int error_number = 0;
  if (!write_all(temporary.fd(), bytes, &error_number))
    fail_and_remove("writing " + std::to_string(bytes.size()) + " bytes to '" + temp_path + "' failed", error_number);
  // The data must be on disk before the rename makes it visible under the real name; otherwise a
  // crash could leave an empty file where the old one was.
  if (::fsync(temporary.fd()) != 0 && errno != EINVAL && errno != EROFS)
    fail_and_remove("flushing '" + temp_path + "' failed", errno);
  if (const int rename_error = temporary.rename_over_target(); rename_error != 0)
    fail_and_remove("cannot rename '" + temp_path + "' over the target", rename_error);
}

}  // namespace

void write_file_atomic(const std::string& path, std::span<const std::byte> bytes) { write_atomically(path, bytes, nullptr); }

void write_file_atomic(const std::string& path, std::span<const std::byte> bytes, ScannedFolders& scanned) {
  write_atomically(path, bytes, &scanned);
}

void write_file_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

// Signals are process-wide, so the list of temporaries a signal handler must remove is too: the
// one piece of global state in the library, written only by RegisteredTemporary and read only by
// remove_temporary_files_now. Lock-free atomics, so a handler can read them.
namespace {
std::array<std::atomic<const char*>, kTemporarySlots> g_temporaries{};
static_assert(std::atomic<const char*>::is_always_lock_free);
}  // namespace

RegisteredTemporary::RegisteredTemporary(const std::string& path) : path_(path) {
  for (std::size_t i = 0; i < kTemporarySlots; ++i) {
    const char* expected = nullptr;
    if (g_temporaries[i].compare_exchange_strong(expected, path_.c_str())) {
      slot_ = i;
      return;
    }
  }
  // More than kTemporarySlots writes at once: this one is not removed on a signal, but the next
  // write to the same target still recognises it as stale.
}

RegisteredTemporary::~RegisteredTemporary() {
  if (slot_ < kTemporarySlots) g_temporaries[slot_].store(nullptr);
}

void remove_temporary_files_now() noexcept {
  for (const std::atomic<const char*>& slot : g_temporaries)
    if (const char* path = slot.load()) ::unlink(path);
}

void remove_temporary_files_on_signals() {
  struct sigaction action {};
  action.sa_handler = remove_temporaries_and_reraise;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  for (int signal_number : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(signal_number, &action, nullptr);
}

}  // namespace pointvis
