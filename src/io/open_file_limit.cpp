// Room for many files open at once (open_file_limit.h).
#include "io/open_file_limit.h"

#include <dirent.h>
#include <sys/resource.h>

#include <cerrno>

#include "pointvis/error.h"
#include "posix_file.h"

namespace pointvis {
namespace {

// Descriptors left free besides the files asked for: the input's, the temporaries' folder scans,
// the threads' and a library's own.
constexpr std::size_t kSpareDescriptors = 64;

// How many descriptors the process has open (/proc/self/fd, less the one reading it and . and ..);
// 0 where that cannot be read (the limit is then checked against the files alone).
std::size_t open_descriptors() {
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return 0;
  std::size_t entries = 0;
  while (::readdir(dir) != nullptr) ++entries;
  ::closedir(dir);
  return entries > 3 ? entries - 3 : 0;
}

}  // namespace

void make_room_for_open_files(std::size_t files, const std::string& path) {
  struct rlimit limit {};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) return;  // nothing known: the opens will say
  const std::size_t needed = open_descriptors() + files + kSpareDescriptors;
  if (limit.rlim_cur == RLIM_INFINITY || needed <= limit.rlim_cur) return;
  if (limit.rlim_max != RLIM_INFINITY && needed > limit.rlim_max)
    throw_write_failed(path, std::to_string(files) + " files written at once need " + std::to_string(needed) +
                                 " open files, more than this process may have open (" + std::to_string(limit.rlim_max) +
                                 ", the hard limit of `ulimit -n`); raise that limit to " + std::to_string(needed) +
                                 " (ulimit -n, limits.conf) or give fewer cameras per run");
  limit.rlim_cur = static_cast<rlim_t>(needed);
  if (::setrlimit(RLIMIT_NOFILE, &limit) != 0)
    throw_write_failed(path, std::to_string(files) + " files written at once need " + std::to_string(needed) +
                                 " open files, and the limit could not be raised to that: " + os_reason(errno));
}

}  // namespace pointvis
