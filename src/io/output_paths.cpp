// Checking a command's outputs before its work (include/pointvis/files.h: prepare_outputs).
//
// Files are compared by identity (device and inode), not by spelling: `a.ply`, `./a.ply`, a hard
// link and a symbolic link to it are one file, and writing any of them would destroy the input.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "pointvis/error.h"
#include "pointvis/files.h"
#include "posix_file.h"

namespace pointvis {
namespace {

struct FileIdentity {
  dev_t device = 0;
  ino_t inode = 0;
  bool operator==(const FileIdentity&) const = default;
};

std::optional<FileIdentity> identity_of(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return std::nullopt;
  return FileIdentity{info.st_dev, info.st_ino};
}

std::string quoted(const NamedPath& p) { return p.name + " '" + p.path + "'"; }

// A new file can be made in `folder` (what matters, whatever the permission bits say: root
// writes into a mode-555 folder, nobody writes into a read-only file system).
void require_writable_folder(const std::string& folder, const NamedPath& output) {
  std::random_device device;
  const std::string probe = folder + "/.pointvis-probe-" + std::to_string(device()) + std::to_string(::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    const int error_number = errno;
    throw_write_failed(output.path, output.name + ": cannot write in the folder '" + folder + "': " +
                                        os_reason(error_number));
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

void create_folder(const std::filesystem::path& folder, const NamedPath& output) {
  std::error_code ec;
  if (folder.empty() || std::filesystem::is_directory(folder, ec)) return;
  std::filesystem::create_directories(folder, ec);
  if (ec)
    throw_write_failed(output.path, output.name + ": cannot create the folder '" + folder.string() + "': " + ec.message());
}

std::string folder_of(const std::string& path) {
  const std::string folder = std::filesystem::path(path).parent_path().string();
  return folder.empty() ? std::string(".") : folder;
}

// What two outputs are compared by: the identity of an existing file, else the absolute path with
// every existing part resolved (two new files are one when they will be created at one path).
struct OutputKey {
  std::optional<FileIdentity> identity;
  std::string new_path;
  bool operator==(const OutputKey&) const = default;
};

}  // namespace

void prepare_outputs(std::span<const NamedPath> inputs, std::span<const NamedPath> outputs,
                     std::span<const NamedPath> folders) {
  struct Input {
    FileIdentity identity;
    const NamedPath* named;
  };
  std::vector<Input> input_files;
  for (const NamedPath& in : inputs)
    if (in.path != "-" && !in.path.empty())
      if (auto id = identity_of(in.path)) input_files.push_back({*id, &in});

  // Refusals first, before anything is created.
  std::vector<std::pair<OutputKey, const NamedPath*>> keys;
  int standard_outputs = 0;
  for (const NamedPath& out : outputs) {
    if (out.path.empty()) continue;
    if (out.path == "-") {
      if (++standard_outputs > 1)
        throw_bad_argument("more than one output is '-' (standard output): " + out.name + " and another");
      continue;
    }
    const std::string target = resolve_output_target(out.path);
    OutputKey key;
    key.identity = identity_of(target);
    if (key.identity) {
      for (const Input& in : input_files)
        if (in.identity == *key.identity)
          throw_bad_argument(quoted(out) + " is the same file as the input " + quoted(*in.named) +
                             ": writing it would destroy the input; choose another output name");
      std::error_code ec;
      if (std::filesystem::is_directory(target, ec))
        throw_write_failed(out.path, out.name + " names a folder; expected a file name");
    } else {
      std::error_code ec;
      key.new_path = std::filesystem::weakly_canonical(std::filesystem::absolute(target), ec).string();
      if (ec) key.new_path = std::filesystem::absolute(target).lexically_normal().string();
    }
    for (const auto& [other_key, other] : keys)
      if (other_key == key)
        throw_bad_argument(quoted(*other) + " and " + quoted(out) +
                           " name the same file: give each output its own name");
    keys.emplace_back(std::move(key), &out);
  }
  for (const NamedPath& folder : folders) {
    if (folder.path.empty()) continue;
    std::error_code ec;
    if (std::filesystem::exists(folder.path, ec) && !std::filesystem::is_directory(folder.path, ec))
      throw_write_failed(folder.path, folder.name + " names an existing file; expected a folder");
    if (auto id = identity_of(folder.path))
      for (const Input& in : input_files)
        if (in.identity == *id) throw_bad_argument(quoted(folder) + " is the input " + quoted(*in.named));
  }

  // Then every location must take a new file: folders made as `mkdir -p` would, and written to.
  for (const NamedPath& out : outputs) {
    if (out.path.empty() || out.path == "-") continue;
    const std::string target = resolve_output_target(out.path);
    struct stat info {};
    if (::stat(target.c_str(), &info) == 0 && !S_ISREG(info.st_mode)) continue;  // written in place
    create_folder(std::filesystem::path(target).parent_path(), out);
    require_writable_folder(folder_of(target), out);
  }
  for (const NamedPath& folder : folders) {
    if (folder.path.empty()) continue;
    create_folder(folder.path, folder);
    require_writable_folder(folder.path, folder);
  }
}

}  // namespace pointvis
