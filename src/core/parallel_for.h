// Internal: the one place the library hands work to threads (oneTBB from Debian's libtbb-dev).
#pragma once

#include <algorithm>
#include <cstddef>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace pointvis {

/// Runs `work` (which hands its parts to TBB) on `threads` threads (0 = all cores). An arena of
/// our own only when asked for fewer (or more) threads than the current one has: making one costs
/// about as much as a small view's whole pass.
template <class Work>
void on_threads(int threads, const Work& work) {
  if (threads <= 0 || threads == tbb::this_task_arena::max_concurrency()) {
    work();
  } else {
    tbb::task_arena arena(threads);
    arena.execute(work);
  }
}

/// Whether parallel_ranges(n, threads, grain, ...) makes its one call body(0, n) on the calling
/// thread, without TBB (thread_slot() there is the caller's, not a slot of its own).
inline bool runs_on_calling_thread(std::size_t n, int threads, std::size_t grain) { return threads == 1 || n <= grain; }

/// Calls body(begin, end) on disjoint ranges covering [0, n), on `threads` threads (0 = all
/// cores; 1 = on the calling thread, without TBB). Ranges are at least `grain` long. The body
/// must not throw. Which range runs on which thread varies; callers make results independent of it.
template <class Body>
void parallel_ranges(std::size_t n, int threads, std::size_t grain, const Body& body) {
  if (n == 0) return;
  if (runs_on_calling_thread(n, threads, grain)) {
    body(std::size_t{0}, n);
    return;
  }
  on_threads(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  });
}

/// The calling thread's slot in the arena it runs in: inside parallel_ranges(n, threads, ...)'s
/// body, in [0, resolved_threads(threads)) (on_threads runs the work in an arena of exactly that
/// many slots), and one slot runs one range at a time, so per-slot buffers need no atomics.
inline int thread_slot() { return std::max(0, tbb::this_task_arena::current_thread_index()); }

/// The thread count `threads` resolves to (0 = all cores TBB may use).
inline int resolved_threads(int threads) {
  return threads > 0 ? threads : std::max(1, tbb::this_task_arena::max_concurrency());
}

}  // namespace pointvis
