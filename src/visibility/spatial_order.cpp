// A spatial (Morton, Z-order) point order: neighbours in space become neighbours in memory, so a
// view's projection pass writes neighbouring pixels one after another and its per-pixel buffers
// stay in cache. A one-time cost per cloud that every later view reuses.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "cell_order.h"
#include "core/gather.h"
#include "core/radix_sort.h"
#include "core/parallel_for.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {
namespace {

// Spreads the low 21 bits of v so that bit k lands on bit 3k.
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFull;
  v = (v | v << 16) & 0x1F0000FF0000FFull;
  v = (v | v << 8) & 0x100F00F00F00F00Full;
  v = (v | v << 4) & 0x10C30C30C30C30C3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

}  // namespace

namespace detail {

std::vector<std::uint32_t> cell_order(std::span<const Vec3f> positions, int cell_bits, bool hash_ties, int threads) {
  const std::size_t n = positions.size();
  // The order holds 32-bit indices, for spatial_order and the normals estimate's own order alike.
  if (n >= kNoPoint) throw_bad_argument("spatial_order: more than 2^32 - 1 points");
  const Bounds bb = bounding_box(positions);
  const double extent = std::max({double(bb.max.x) - bb.min.x, double(bb.max.y) - bb.min.y, double(bb.max.z) - bb.min.z});
  // One cube over the box keeps the cells cubic, so the curve treats the axes alike.
  const double top = double((std::uint64_t{1} << cell_bits) - 1);
  const double scale = extent > 0 && std::isfinite(extent) ? top / extent : 0.0;
  auto cell = [&](float v, float lo) {
    const double c = (double(v) - lo) * scale;
    return static_cast<std::uint64_t>(std::clamp(c, 0.0, top));
  };
  // The hash takes the key's low 32 bits, below a code of at most 30.
  const int tie_bits = hash_ties ? 32 : 0;
  // (key, index) pairs in index order, sorted by key with a stable radix sort (core/radix_sort.h):
  // equal keys keep their index order, so the order is deterministic and the one a sort of the
  // pairs gives. For 10^6 points: 82-91 ms with std::sort of the pairs, 44-47 ms (2 threads).
  struct Keyed {
    std::uint64_t code;
    std::uint32_t index;
  };
  HugeArray<Keyed> keyed;
  keyed.resize_for_overwrite(n);
  parallel_ranges(n, threads, 1 << 15, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Vec3f p = positions[i];
      std::uint64_t key = ~std::uint64_t{0};  // unusable points have no cell: they go last
      if (is_usable_position(p)) {
        key = (spread_bits(cell(p.x, bb.min.x)) | spread_bits(cell(p.y, bb.min.y)) << 1 | spread_bits(cell(p.z, bb.min.z)) << 2)
              << tie_bits;
        if (hash_ties) {
          std::uint32_t x, y, z;
          std::memcpy(&x, &p.x, 4);
          std::memcpy(&y, &p.y, 4);
          std::memcpy(&z, &p.z, 4);
          std::uint64_t h = (std::uint64_t{x} * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t{y} * 0xC2B2AE3D27D4EB4Full) ^
                            (std::uint64_t{z} * 0x165667B19E3779F9ull);
          h ^= h >> 29;
          key |= h >> 32;
        }
      }
      keyed[i] = {key, static_cast<std::uint32_t>(i)};
    }
  });
  const std::span<const Keyed> all(keyed.data(), keyed.size());
  const HugeArray<Keyed> sorted =
      stable_radix_sort<Keyed>(std::span(&all, 1), [](const Keyed& k) { return k.code; }, 64, threads, &keyed);
  std::vector<std::uint32_t> order(n);
  for (std::size_t j = 0; j < n; ++j) order[j] = sorted[j].index;
  return order;
}

}  // namespace detail

std::vector<std::uint32_t> spatial_order(std::span<const Vec3f> positions) {
  return detail::cell_order(positions, 21, false, 0);
}

PointCloud reorder_points(const PointCloud& cloud, std::span<const std::uint32_t> order) {
  if (order.size() != cloud.size())
    throw_bad_argument("reorder_points: an order of " + std::to_string(order.size()) + " entries for " +
                       std::to_string(cloud.size()) + " points");
  for (std::size_t j = 0; j < order.size(); ++j)
    if (order[j] >= cloud.size())
      throw_bad_argument("reorder_points: order[" + std::to_string(j) + "] = " + std::to_string(order[j]) +
                         " is not a point index (the cloud has " + std::to_string(cloud.size()) + " points)");
  auto gather = [&](const auto& in, auto& out) {
    if (!in.empty()) out = detail::gathered(in, order);
  };
  PointCloud out;
  out.origin = cloud.origin;
  gather(cloud.positions, out.positions);
  gather(cloud.normals, out.normals);
  gather(cloud.colors, out.colors);
  out.extra.reserve(cloud.extra.size());
  for (const ScalarAttribute& a : cloud.extra) {
    ScalarAttribute b{a.name, a.type, {}};
    gather(a.values, b.values);
    out.extra.push_back(std::move(b));
  }
  return out;
}

}  // namespace pointvis
