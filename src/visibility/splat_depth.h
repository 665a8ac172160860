// Internal: a depth buffer of screen-aligned disks, one per point.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "pointvis/camera.h"

namespace pointvis {

/// Per pixel, the nearest depth of any candidate point whose disk of `world_radius` (projected
/// at the point's depth, at least half a pixel) covers the pixel centre; +inf elsewhere.
std::vector<float> splat_depth_buffer(const Camera& camera, std::span<const Vec3f> positions,
                                      std::span<const std::uint8_t> candidates, double world_radius);

/// The disk of one point, shared by splat_depth_buffer and the fast path so they cover the same
/// pixels: calls cover(x, y) for every pixel of the disk of world radius `r_world` around the image
/// point (u, v) at depth z, and for the point's own pixel whatever the radius. `f` = min(fx, fy).
/// Returns false (covering nothing) when the disk misses the image.
struct DiskRows {
  int y0, y1, x0, x1;
};
template <class Cover>
inline bool splat_disk(float u, float v, float z, float r_world, float f, bool orthographic, int w, int h,
                       const Cover& cover, DiskRows* bounds = nullptr) {
  constexpr float kMaxRadius = 64;
  const float r = std::clamp(r_world * f / (orthographic ? 1.0f : z), 0.5f, kMaxRadius);
  if (!(u > -r && v > -r && u < static_cast<float>(w) + r && v < static_cast<float>(h) + r)) return false;
  const int x0 = std::max(0, static_cast<int>(std::floor(u - r))), x1 = std::min(w - 1, static_cast<int>(std::floor(u + r)));
  const int y0 = std::max(0, static_cast<int>(std::floor(v - r))), y1 = std::min(h - 1, static_cast<int>(std::floor(v + r)));
  if (bounds) *bounds = {y0, y1, x0, x1};
  const float r2 = r * r;
  const int own_x = static_cast<int>(u), own_y = static_cast<int>(v);
  for (int y = y0; y <= y1; ++y) {
    const float dy = static_cast<float>(y) + 0.5f - v;
    for (int x = x0; x <= x1; ++x) {
      const float dx = static_cast<float>(x) + 0.5f - u;
      // The point's own pixel always counts, whatever the radius.
      if (dx * dx + dy * dy <= r2 || (x == own_x && y == own_y)) cover(x, y);
    }
  }
  return true;
}

}  // namespace pointvis
