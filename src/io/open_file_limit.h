// Internal: room for many files open at once (the streamed masks hold every view's file open
// until the run ends).
#pragma once

#include <cstddef>
#include <string>

namespace pointvis {

/// Makes sure `files` more descriptors can be open at once, besides those open now and a few
/// spare: where the process's soft limit (RLIMIT_NOFILE, `ulimit -n`; 1024 on most systems) is
/// lower, it is raised, up to the hard limit. Throws Error(write_failed) naming `path` (the first
/// of those files) when even the hard limit is too low, saying how many are needed, so a run with
/// thousands of outputs fails before it starts rather than at its 1020th file.
void make_room_for_open_files(std::size_t files, const std::string& path);

}  // namespace pointvis
