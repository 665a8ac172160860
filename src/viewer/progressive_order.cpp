// Coarse-first point order for the viewer (viewer.h): a stride of the file first, then strided
// levels of the Morton order of the rest.
#include <bit>
#include <cstdint>

#include "core/gather.h"
#include "pointvis/error.h"
#include "pointvis/viewer.h"

namespace pointvis {
namespace {

// The Morton order of the points `subset` names, as indices into `positions`.
std::vector<std::uint32_t> morton_order_of(std::span<const Vec3f> positions, std::span<const std::uint32_t> subset) {
  std::vector<std::uint32_t> order = spatial_order(detail::gathered(positions, subset));
  for (std::uint32_t& i : order) i = subset[i];
  return order;
}

}  // namespace

std::size_t first_level_stride(std::size_t n, std::size_t first_level_points) {
  if (first_level_points == 0) throw_bad_argument("progressive_order: first_level_points must be at least 1");
  return n == 0 ? 1 : (n + first_level_points - 1) / first_level_points;
}

std::vector<std::uint32_t> progressive_first_level(std::span<const Vec3f> positions, std::size_t first_level_points) {
  const std::size_t n = positions.size();
  const std::size_t stride = first_level_stride(n, first_level_points);
  std::vector<std::uint32_t> picks;
  picks.reserve(n / stride + 1);
  for (std::size_t i = 0; i < n; i += stride) picks.push_back(static_cast<std::uint32_t>(i));
  return morton_order_of(positions, picks);
}

ProgressiveOrder progressive_order(std::span<const Vec3f> positions, std::size_t first_level_points) {
  const std::size_t n = positions.size();
  const std::size_t stride = first_level_stride(n, first_level_points);
  ProgressiveOrder result;
  result.level_begin.push_back(0);
  if (n == 0) return result;
  result.order = progressive_first_level(positions, first_level_points);
  result.level_begin.push_back(result.order.size());
  if (stride == 1) return result;

  std::vector<std::uint32_t> rest;
  rest.reserve(n - result.order.size());
  for (std::size_t i = 0; i < n; ++i)
    if (i % stride != 0) rest.push_back(static_cast<std::uint32_t>(i));
  const std::vector<std::uint32_t> morton = morton_order_of(positions, rest);
  const std::size_t m = morton.size();
  int stride_bits = 0;  // L: the rest's first level is every 2^L-th of its Morton order
  while (stride_bits < 40 && (m >> stride_bits) > first_level_points) ++stride_bits;
  const std::size_t levels = static_cast<std::size_t>(stride_bits) + 1;

  // Level (among the rest's) of Morton rank i: 0 when i is a multiple of 2^L, else L - (position
  // of its lowest set bit).
  auto level_of = [stride_bits](std::size_t i) -> std::size_t {
    const std::size_t low = i & ((std::size_t{1} << stride_bits) - 1);
    if (low == 0) return 0;
    return static_cast<std::size_t>(stride_bits - std::countr_zero(low));
  };
  std::vector<std::size_t> count(levels, 0);
  for (std::size_t i = 0; i < m; ++i) ++count[level_of(i)];
  std::vector<std::size_t> next(levels, 0);
  for (std::size_t l = 0; l < levels; ++l) {
    next[l] = result.level_begin.back();
    result.level_begin.push_back(result.level_begin.back() + count[l]);
  }
  result.order.resize(n);
  for (std::size_t i = 0; i < m; ++i) result.order[next[level_of(i)]++] = morton[i];
  // An empty level (fewer points than the stride's pattern) would be a zero-length chunk: drop it.
  std::vector<std::size_t> begin{0};
  for (std::size_t l = 1; l < result.level_begin.size(); ++l)
    if (result.level_begin[l] != begin.back()) begin.push_back(result.level_begin[l]);
  result.level_begin = std::move(begin);
  return result;
}

}  // namespace pointvis
