// Stage 2, view-point visibility (paper section 2.5), as a point depth buffer.
//
// The paper keeps a depth-sorted list per pixel and inserts every point with a quicksort step;
// only the first element of each list is ever used. Keeping just the nearest point per pixel
// gives the same first element in one linear pass. Each pixel holds one 64-bit key,
// (depth bits << 32) | point index: for positive floats the IEEE bit pattern orders like the
// value, so the smallest key is the nearest point, and equal depths resolve to the lower index.
#include <limits>
#include <string>

#include "depth_key.h"
#include "core/projection.h"
#include "pointvis/error.h"
#include "pointvis/visibility.h"

namespace pointvis {

std::vector<std::uint64_t> build_depth_keys(const Camera& camera, std::span<const Vec3f> positions,
                                            std::span<const std::uint8_t> candidates) {
  if (!candidates.empty() && candidates.size() != positions.size())
    throw_bad_argument("build_depth_keys: " + std::to_string(candidates.size()) + " candidate flags for " +
                       std::to_string(positions.size()) + " points; expected one per point, or none for all");
  const auto pixels = static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height);
  std::vector<std::uint64_t> keys(pixels, kEmptyDepthKey);
  const detail::ProjectionMatrix P = detail::projection_matrix(camera);
  const bool all = candidates.empty();
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!all && !candidates[i]) continue;
    std::uint32_t pixel;
    float depth;
    if (!detail::project_to_pixel(P, camera.width, camera.height, positions[i], pixel, depth)) continue;
    const std::uint64_t key = make_depth_key(depth, static_cast<std::uint32_t>(i));
    if (key < keys[pixel]) keys[pixel] = key;
  }
  return keys;
}

DepthBuffer depth_buffer_from_keys(int width, int height, std::span<const std::uint64_t> keys) {
  DepthBuffer b;
  b.width = width;
  b.height = height;
  b.depth.resize(keys.size());
  b.point.resize(keys.size());
  for (std::size_t p = 0; p < keys.size(); ++p) {
    if (keys[p] == kEmptyDepthKey) {
      b.depth[p] = std::numeric_limits<float>::infinity();
      b.point[p] = kNoPoint;
    } else {
      b.depth[p] = depth_of_key(keys[p]);
      b.point[p] = index_of_key(keys[p]);
    }
  }
  return b;
}

DepthBuffer build_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                               std::span<const std::uint8_t> candidates) {
  validate_camera(camera);
  if (positions.size() >= kNoPoint) throw_bad_argument("more than 2^32 - 1 points in one depth buffer");
  auto keys = build_depth_keys(camera, positions, candidates);
  return depth_buffer_from_keys(camera.width, camera.height, keys);
}

std::size_t keep_depth_winners(const DepthBuffer& buffer, std::span<std::uint8_t> visible) {
  std::vector<std::uint8_t> winner(visible.size(), 0);
  for (std::uint32_t i : buffer.point)
    if (i != kNoPoint) {
      if (i >= visible.size())
        throw_bad_argument("keep_depth_winners: the depth buffer names point " + std::to_string(i) + " of a mask of " +
                           std::to_string(visible.size()) + "; expected the buffer of these points");
      winner[i] = 1;
    }
  std::size_t cleared = 0;
  for (std::size_t i = 0; i < visible.size(); ++i) {
    cleared += visible[i] && !winner[i];
    visible[i] = visible[i] && winner[i];
  }
  return cleared;
}

}  // namespace pointvis
