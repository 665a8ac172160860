// Internal: what the streamed passes (src/stream/) share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "pointvis/error.h"
#include "pointvis/stream.h"

namespace pointvis {

/// Runs `phase`; then, in a distributed run, learns whether any process failed in it, so that all
/// stop together: this process's own error is rethrown, and one elsewhere becomes Error(bad_input)
/// saying so (that process reports its own).
template <class Phase>
void agree(const StreamPart& part, Phase&& phase) {
  std::exception_ptr failure;
  try {
    phase();
  } catch (...) {
    failure = std::current_exception();
  }
  const bool any = part.any_failed ? part.any_failed(failure != nullptr) : failure != nullptr;
  if (failure) std::rethrow_exception(failure);
  if (any) throw_bad_input(ErrorLocation{}, "another process of the distributed run failed (it reports why)");
}

/// The bounds over every process (`part.min_f64`), or `local` alone.
CoordinateBounds reduce_bounds(const CoordinateBounds& local, const StreamPart& part);

/// stream_point_spacing, also returning the coordinate bounds of the pass over every point (of
/// this process) and counting the whole-file passes it made in `passes`.
double stream_point_spacing_pass(const std::string& path, std::size_t samples, std::uint64_t seed, const StreamPart& part,
                                 const PointReadOptions& read, CoordinateBounds* bounds, std::size_t* passes);

}  // namespace pointvis
