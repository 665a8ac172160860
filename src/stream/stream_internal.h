// Internal: what the streamed passes (src/stream/) share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <iterator>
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

/// The per-view counts a distributed run adds up over its processes (StreamPart::sum_u64), in the
/// order they travel: kSummedViewCounts values a view, put and taken by the two functions below.
inline constexpr std::size_t VisibilityStats::*kSummedViewCountFields[] = {
    &VisibilityStats::points_in,     &VisibilityStats::outside_view,  &VisibilityStats::back_points,
    &VisibilityStats::depth_hidden,  &VisibilityStats::window_hidden, &VisibilityStats::surface_added,
    &VisibilityStats::surface_removed, &VisibilityStats::visible};
inline constexpr std::size_t kSummedViewCounts = std::size(kSummedViewCountFields);

/// `view`'s summed counts into counts[0, kSummedViewCounts).
inline void put_summed_counts(const VisibilityStats& view, std::uint64_t* counts) {
  for (std::size_t c = 0; c < kSummedViewCounts; ++c) counts[c] = view.*kSummedViewCountFields[c];
}

/// counts[0, kSummedViewCounts) into `view`'s summed counts (its other fields are left as they are).
inline void take_summed_counts(const std::uint64_t* counts, VisibilityStats& view) {
  for (std::size_t c = 0; c < kSummedViewCounts; ++c) view.*kSummedViewCountFields[c] = counts[c];
}

/// The bounds over every process (`part.min_f64`), or `local` alone.
CoordinateBounds reduce_bounds(const CoordinateBounds& local, const StreamPart& part);

/// stream_point_spacing, also returning the coordinate bounds of the pass over every point (of
/// this process) and counting the whole-file passes it made in `passes`.
double stream_point_spacing_pass(const std::string& path, std::size_t samples, std::uint64_t seed, const StreamPart& part,
                                 const PointReadOptions& read, CoordinateBounds* bounds, std::size_t* passes);

}  // namespace pointvis
