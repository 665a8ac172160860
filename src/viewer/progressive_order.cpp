// Coarse-first point order for the viewer (viewer.h): strided levels of the Morton order.
#include <bit>
#include <cstdint>

#include "pointvis/error.h"
#include "pointvis/viewer.h"

namespace pointvis {

ProgressiveOrder progressive_order(std::span<const Vec3f> positions, std::size_t first_level_points) {
  if (first_level_points == 0) throw_bad_argument("progressive_order: first_level_points must be at least 1");
  ProgressiveOrder result;
  const std::size_t n = positions.size();
  result.level_begin.push_back(0);
  if (n == 0) return result;

  const std::vector<std::uint32_t> morton = spatial_order(positions);
  int stride_bits = 0;  // L: stride 2^L
  while (stride_bits < 40 && (n >> stride_bits) > first_level_points) ++stride_bits;
  const std::size_t levels = static_cast<std::size_t>(stride_bits) + 1;

  // Level of Morton rank i: 0 when i is a multiple of 2^L, else L - (position of its lowest set bit).
  auto level_of = [stride_bits](std::size_t i) -> std::size_t {
    const std::size_t low = i & ((std::size_t{1} << stride_bits) - 1);
    if (low == 0) return 0;
    return static_cast<std::size_t>(stride_bits - std::countr_zero(low));
  };
  std::vector<std::size_t> count(levels, 0);
  for (std::size_t i = 0; i < n; ++i) ++count[level_of(i)];
  std::vector<std::size_t> next(levels, 0);
  for (std::size_t l = 0; l < levels; ++l) {
    next[l] = result.level_begin.back();
    result.level_begin.push_back(result.level_begin.back() + count[l]);
  }
  result.order.resize(n);
  for (std::size_t i = 0; i < n; ++i) result.order[next[level_of(i)]++] = morton[i];
  // An empty level (N smaller than the stride's pattern) would be a zero-length chunk: drop it.
  std::vector<std::size_t> begin{0};
  for (std::size_t l = 1; l < result.level_begin.size(); ++l)
    if (result.level_begin[l] != begin.back()) begin.push_back(result.level_begin[l]);
  result.level_begin = std::move(begin);
  return result;
}

}  // namespace pointvis
