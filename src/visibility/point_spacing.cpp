// Typical point spacing, used to derive the surface-mode depth tolerance from the data.
// Hand-written: a hashed uniform grid answers the few thousand nearest-neighbour queries this
// needs faster than building a k-d tree over every point.
#include <algorithm>
#include <cmath>
#include <limits>

#include "pointvis/visibility.h"

namespace pointvis {
namespace {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

double estimate_point_spacing(std::span<const Vec3f> positions, std::size_t samples, std::uint64_t seed) {
  const std::size_t n = positions.size();
  if (n < 2 || samples == 0) return 0;
  const Bounds bb = bounding_box(positions);
  const double ex = double(bb.max.x) - bb.min.x, ey = double(bb.max.y) - bb.min.y, ez = double(bb.max.z) - bb.min.z;
  // Points on a surface: spacing ~ sqrt(area / n); the box's surface area stands in for the
  // unknown area. A cell of that size holds a few points, so a query touches few of them.
  const double area = 2 * (ex * ey + ey * ez + ez * ex);
  double cell = std::sqrt(std::max(area, 1e-30) / static_cast<double>(n));
  const double longest = std::max({ex, ey, ez});
  if (!(cell > 0) || !std::isfinite(cell)) return 0;
  cell = std::max(cell, longest / 1.0e6);  // keeps grid coordinates within 21 bits
  auto coord = [&](float v, float lo) { return static_cast<std::uint64_t>((double(v) - lo) / cell); };
  auto key_of = [](std::uint64_t x, std::uint64_t y, std::uint64_t z) { return (x << 42) | (y << 21) | z; };
  // Points bucketed by a hash of their cell (counting sort: two linear passes, no comparison
  // sort). Cells that share a bucket only add candidates; every candidate's true distance is
  // measured, so the nearest neighbour found is the same as with an exact cell index.
  std::size_t buckets = 1;
  while (buckets < 2 * n) buckets <<= 1;
  const std::uint64_t mask = buckets - 1;
  auto bucket_of = [mask](std::uint64_t key) { return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 17 & mask); };
  std::vector<std::uint32_t> start(buckets + 2, 0), members(n);
  std::vector<std::uint32_t> bucket(n);
  // Unusable points (NaN or infinite coordinates, PointCloud) are left out: they have no cell
  // (converting NaN to an integer is undefined) and no neighbour. They take the bucket past the
  // last, which no query visits.
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f p = positions[i];
    bucket[i] = is_usable_position(p)
                    ? static_cast<std::uint32_t>(bucket_of(key_of(coord(p.x, bb.min.x), coord(p.y, bb.min.y), coord(p.z, bb.min.z))))
                    : static_cast<std::uint32_t>(buckets);
    ++start[bucket[i] + 1];
  }
  for (std::size_t b = 0; b <= buckets; ++b) start[b + 1] += start[b];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[fill[bucket[i]]++] = static_cast<std::uint32_t>(i);
  }
  const std::uint64_t gx = coord(bb.max.x, bb.min.x), gy = coord(bb.max.y, bb.min.y), gz = coord(bb.max.z, bb.min.z);

  std::vector<double> nearest;
  std::uint64_t state = seed;
  const std::size_t m = std::min(samples, n);
  for (std::size_t s = 0; s < m; ++s) {
    const std::size_t i = m == n ? s : static_cast<std::size_t>(splitmix64(state) % n);
    const Vec3f p = positions[i];
    if (!is_usable_position(p)) continue;
    const auto cx = static_cast<long long>(coord(p.x, bb.min.x)), cy = static_cast<long long>(coord(p.y, bb.min.y)),
               cz = static_cast<long long>(coord(p.z, bb.min.z));
    double best = std::numeric_limits<double>::infinity();
    // Grow shells of cells until the nearest point found is closer than every unvisited cell.
    for (long long ring = 0; ring <= 16; ++ring) {
      for (long long dz = -ring; dz <= ring; ++dz)
        for (long long dy = -ring; dy <= ring; ++dy)
          for (long long dx = -ring; dx <= ring; ++dx) {
            if (std::max({std::llabs(dx), std::llabs(dy), std::llabs(dz)}) != ring) continue;
            const long long x = cx + dx, y = cy + dy, z = cz + dz;
            if (x < 0 || y < 0 || z < 0 || x > static_cast<long long>(gx) || y > static_cast<long long>(gy) ||
                z > static_cast<long long>(gz))
              continue;
            const std::uint64_t k = key_of(static_cast<std::uint64_t>(x), static_cast<std::uint64_t>(y), static_cast<std::uint64_t>(z));
            const std::size_t cell_bucket = bucket_of(k);
            for (std::uint32_t slot = start[cell_bucket]; slot < start[cell_bucket + 1]; ++slot) {
              const std::uint32_t j = members[slot];
              if (j == i) continue;
              const Vec3f d = positions[j] - p;
              const double dist = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
              if (dist > 0) best = std::min(best, dist);  // duplicates carry no spacing information
            }
          }
      if (best <= static_cast<double>(ring) * cell) break;
    }
    if (std::isfinite(best)) nearest.push_back(best);
  }
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
  return nearest[nearest.size() / 2];
}

}  // namespace pointvis
