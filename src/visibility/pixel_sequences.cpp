// The paper's per-pixel point sequences (section 2.5, Figure 2), for analysis.
// A counting sort by pixel (two linear passes) replaces the paper's linked lists, then each
// pixel's short run is sorted by (depth, index), so the order is total and deterministic.
#include <algorithm>
#include <numeric>

#include "pointvis/error.h"
#include "pointvis/visibility.h"
#include "core/projection.h"

namespace pointvis {

PixelSequences build_pixel_sequences(const Camera& camera, std::span<const Vec3f> positions,
                                     std::span<const std::uint8_t> candidates) {
  validate_camera(camera);
  if (positions.size() >= kNoPoint) throw_bad_argument("more than 2^32 - 1 points");
  const auto pixels = static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height);
  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  std::vector<std::uint32_t> pixel_of_point(positions.size(), kNoPoint);
  std::vector<float> depth_of_point(positions.size());
  PixelSequences s;
  s.width = camera.width;
  s.height = camera.height;
  s.begin.assign(pixels + 1, 0);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!candidates.empty() && !candidates[i]) continue;
    std::uint32_t pixel;
    float depth;
    if (!detail::project_to_pixel(P, camera.width, camera.height, positions[i], pixel, depth)) continue;
    pixel_of_point[i] = pixel;
    depth_of_point[i] = depth;
    ++s.begin[pixel + 1];
  }
  std::partial_sum(s.begin.begin(), s.begin.end(), s.begin.begin());
  s.points.resize(s.begin.back());
  s.depths.resize(s.begin.back());
  std::vector<std::uint32_t> fill(s.begin.begin(), s.begin.end() - 1);
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (pixel_of_point[i] != kNoPoint) s.points[fill[pixel_of_point[i]]++] = static_cast<std::uint32_t>(i);
  for (std::size_t p = 0; p < pixels; ++p) {
    auto first = s.points.begin() + s.begin[p], last = s.points.begin() + s.begin[p + 1];
    if (last - first > 1)
      std::sort(first, last, [&](std::uint32_t a, std::uint32_t b) {
        return depth_of_point[a] != depth_of_point[b] ? depth_of_point[a] < depth_of_point[b] : a < b;
      });
    for (auto it = first; it != last; ++it) s.depths[static_cast<std::size_t>(it - s.points.begin())] = depth_of_point[*it];
  }
  return s;
}

std::vector<std::uint32_t> depth_complexity(const PixelSequences& s) {
  std::vector<std::uint32_t> count(s.begin.empty() ? 0 : s.begin.size() - 1);
  for (std::size_t p = 0; p < count.size(); ++p) count[p] = s.begin[p + 1] - s.begin[p];
  return count;
}

}  // namespace pointvis
