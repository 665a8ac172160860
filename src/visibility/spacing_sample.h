// Internal: which points estimate_point_spacing measures (point_spacing.cpp). One definition, so
// that stream_point_spacing (src/stream/) draws exactly the same points from a file and the two
// estimates agree on the same cloud.
#pragma once

#include <algorithm>
#include <cstdint>

namespace pointvis::detail {

/// Calls take(i) for each draw, in order: `samples` indices drawn with replacement from [0, n) by
/// splitmix64 started at `seed`, or every index 0 .. n-1 once when samples >= n.
template <class Take>
void draw_spacing_samples(std::uint64_t n, std::uint64_t samples, std::uint64_t seed, Take&& take) {
  const std::uint64_t m = std::min(samples, n);
  std::uint64_t state = seed;
  for (std::uint64_t s = 0; s < m; ++s) {
    if (m == n) {
      take(s);
      continue;
    }
    // splitmix64 (Steele, Lea and Flood): the next draw of the sequence.
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    take((z ^ (z >> 31)) % n);
  }
}

}  // namespace pointvis::detail
