// Internal: the benchmark's counter-based random numbers (bench_clouds.cpp, the scan simulations),
// so that the value drawn for item i depends on (seed, i) only, never on how many came before.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace pointvis::detail {

/// splitmix64's finaliser over (seed, counter).
inline std::uint64_t hash64(std::uint64_t seed, std::uint64_t counter) {
  std::uint64_t z = seed * 0x9e3779b97f4a7c15ULL + counter * 0xd1b54a32d192ed03ULL + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Uniform in (0, 1]: never 0, so its logarithm is finite.
inline double uniform_open_zero(std::uint64_t bits) { return static_cast<double>((bits >> 11) + 1) * 0x1.0p-53; }

/// A standard normal for (seed, counter), by Box-Muller over two hashed uniforms.
inline double standard_normal(std::uint64_t seed, std::uint64_t counter) {
  const double r = std::sqrt(-2.0 * std::log(uniform_open_zero(hash64(seed, 2 * counter))));
  const double angle = 2.0 * std::numbers::pi * uniform_open_zero(hash64(seed, 2 * counter + 1));
  return r * std::cos(angle);
}

}  // namespace pointvis::detail
